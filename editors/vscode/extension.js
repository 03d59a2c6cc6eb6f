// The asaf-bdi extension: starts `asaf-bdi lsp` for .plan files (docs/editors.md).
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const [command, ...args] = vscode.workspace.getConfiguration("asaf-bdi").get("command");
  client = new LanguageClient(
    "asaf-bdi", "asaf-bdi",
    { command, args },
    { documentSelector: [{ scheme: "file", language: "asaf" },
                         { scheme: "untitled", language: "asaf" }] });
  context.subscriptions.push({ dispose: () => client && client.stop() });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
