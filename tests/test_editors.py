"""What ships in editors/: the TextMate grammar is the Lark grammar's, the editor set-ups
name the server as it is started, and Neovim (where installed) talks to it."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from asaf_bdi.lsp import textmate

EDITORS = Path(__file__).resolve().parent.parent / "editors"


def test_the_textmate_grammar_is_generated_from_the_lark_grammar():
    shipped = EDITORS / "asaf.tmLanguage.json"
    assert shipped.read_text() == textmate.text(), \
        "regenerate it: python -m asaf_bdi.lsp.textmate > editors/asaf.tmLanguage.json"
    # the VS Code extension's copy is the same file
    assert (EDITORS / "vscode" / "syntaxes" / "asaf.tmLanguage.json").read_text() == \
        shipped.read_text()


def test_every_keyword_of_the_lark_grammar_is_highlighted_and_nothing_else():
    grammar = json.loads((EDITORS / "asaf.tmLanguage.json").read_text())
    highlighted = set()
    for rule in grammar["repository"]["keyword"]["patterns"]:
        highlighted |= set(re.fullmatch(r"\\b\(\?:(.*)\)\\b", rule["match"]).group(1).split("|"))
    words = set(re.findall(r'"([a-z][a-z_]*)"', (Path(textmate.__file__).parents[2] /
                                                   "grammar" / "asaf.lark").read_text()))
    assert highlighted == words == set(textmate.grammar_keywords())
    for rule in grammar["repository"].values():  # every pattern is a valid expression
        for pattern in [rule] + rule.get("patterns", []):
            for key in ("match", "begin", "end"):
                if key in pattern:
                    re.compile(pattern[key])


def test_a_keyword_added_to_the_grammar_without_a_scope_stops_the_generation(monkeypatch):
    monkeypatch.setattr(textmate, "grammar_keywords", lambda: frozenset({"plan", "newword"}))
    with pytest.raises(ValueError, match="newword"):
        textmate.grammar()


def test_the_emacs_mode_lists_the_grammars_keywords():
    el = (EDITORS / "emacs" / "asaf-mode.el").read_text()
    block = re.search(r"\(defvar asaf-mode-keywords\s+'\((.*?)\)", el, re.S).group(1)
    assert set(re.findall(r'"([a-z_]+)"', block)) == set(textmate.grammar_keywords())
    assert '("asaf-bdi" "lsp")' in el


def test_the_vscode_extension_starts_the_server_for_plan_files():
    pkg = json.loads((EDITORS / "vscode" / "package.json").read_text())
    (lang,) = pkg["contributes"]["languages"]
    assert lang["extensions"] == [".plan"]
    (gram,) = pkg["contributes"]["grammars"]
    assert gram["scopeName"] == "source.asaf" and (EDITORS / "vscode" / gram["path"]).is_file()
    default = pkg["contributes"]["configuration"]["properties"]["asaf-bdi.command"]["default"]
    assert default == ["asaf-bdi", "lsp"]
    assert "vscode-languageclient/node" in (EDITORS / "vscode" / "extension.js").read_text()


@pytest.mark.skipif(shutil.which("nvim") is None, reason="Neovim is not installed here")
def test_neovim_with_the_shipped_setup_shows_diagnostics_and_hover(tmp_path):
    pytest.importorskip("pygls")
    (tmp_path / "broken.plan").write_text(
        'goal greet(Who);\n\non +door(open) => greet(someone);\n\n'
        'plan greet(W) {\n    mind.alert(future_pain, "hi", 3);\n}\n')
    (tmp_path / "probe.lua").write_text("""
vim.wait(30000, function() return #vim.diagnostic.get(0) > 0 end, 100)
local out = {}
for _, d in ipairs(vim.diagnostic.get(0)) do
  table.insert(out, string.format("diagnostic %d:%d %s", d.lnum, d.col, d.message))
end
local params = vim.lsp.util.make_position_params()
params.position = { line = 5, character = 8 }
local res = vim.lsp.buf_request_sync(0, "textDocument/hover", params, 10000)
for _, r in pairs(res or {}) do
  if r.result then table.insert(out, "hover " .. r.result.contents.value) end
end
vim.fn.writefile(out, "nvim-out.txt")
vim.cmd("qa!")
""")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               XDG_STATE_HOME=str(tmp_path / "state"), XDG_CACHE_HOME=str(tmp_path / "cache"))
    subprocess.run(["nvim", "--headless", "-u", str(EDITORS / "nvim" / "asaf.lua"),
                    "-c", "edit broken.plan", "-c", "luafile probe.lua"],
                   cwd=tmp_path, env=env, timeout=120, check=True, capture_output=True)
    out = (tmp_path / "nvim-out.txt").read_text()
    assert "diagnostic 2:4 unknown belief door/1" in out
    assert "diagnostic 5:4 mind.alert takes 2 argument(s), not 3" in out
    assert "hover ```asaf" in out and "mind.alert(level: atom, text: string)" in out


def _has_eglot() -> bool:
    if shutil.which("emacs") is None:
        return False
    probe = subprocess.run(["emacs", "--batch", "--eval",
                            "(progn (package-initialize) (require 'eglot))"],
                           capture_output=True, timeout=60)
    return probe.returncode == 0


@pytest.mark.skipif(not _has_eglot(), reason="Emacs with Eglot is not installed here")
def test_emacs_with_the_shipped_mode_and_eglot_shows_diagnostics(tmp_path):
    pytest.importorskip("pygls")
    (tmp_path / "broken.plan").write_text(
        'goal greet(Who);\n\non +door(open) => greet(someone);\n')
    (tmp_path / "probe.el").write_text(f"""
(require 'package)
(package-initialize)
(load "{EDITORS / 'emacs' / 'asaf-mode.el'}")
(find-file "broken.plan")
(run-hooks 'post-command-hook)  ; eglot-ensure connects after the command that opened the file
(let ((mode major-mode) (n 0) (buf (current-buffer)))
  (while (and (< n 600) (null (flymake-diagnostics)))
    (accept-process-output nil 0.1) (setq n (1+ n)))
  (let ((diags (flymake-diagnostics)))
    (with-temp-file "emacs-out.txt"
      (insert (format "mode %s\\n" mode))
      (dolist (d diags)
        (insert (format "diagnostic %s %s\\n"
                        (with-current-buffer buf
                          (save-excursion (goto-char (flymake-diagnostic-beg d))
                                          (format "%d:%d" (1- (line-number-at-pos))
                                                  (current-column))))
                        (flymake-diagnostic-text d)))))))
(kill-emacs 0)
""")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               HOME=str(tmp_path))
    subprocess.run(["emacs", "--batch", "-l", "probe.el"], cwd=tmp_path, env=env, timeout=120,
                   check=True, capture_output=True)
    out = (tmp_path / "emacs-out.txt").read_text()
    assert "mode asaf-mode" in out
    assert "diagnostic 2:4 asaf-bdi: unknown belief door/1" in out


def test_the_editor_pages_setups_are_the_shipped_files():
    """docs/editors.md shows editors/nvim/asaf.lua and editors/emacs/asaf-mode.el as they
    are: the files the editor tests above run."""
    page = (EDITORS.parent / "docs" / "editors.md").read_text()
    blocks = dict(re.findall(r"^```(lua|elisp)\n(.*?)^```", page, flags=re.S | re.M))
    assert blocks["lua"] == (EDITORS / "nvim" / "asaf.lua").read_text()
    assert blocks["elisp"] == (EDITORS / "emacs" / "asaf-mode.el").read_text()
