"""``asaf-bdi lsp``: the language server for .plan files, on stdin and stdout
(asaf_bdi.lsp; docs/editors.md)."""

from __future__ import annotations

from asaf_bdi.commands import SUMMARIES

DESCRIPTION = """\
Speak the Language Server Protocol on stdin and stdout: an editor starts this command
and gets the checker's diagnostics as you type (includes too), hover, go to definition,
find references, completion, document symbols and formatting for .plan files.
docs/editors.md shows the set-up for VS Code, Neovim and Emacs. Needs the lsp extra:
pip install -e '.[lsp]' in the clone (make installs it into .venv)."""


def add(sub) -> None:
    import argparse
    p = sub.add_parser("lsp", help=SUMMARIES["lsp"], description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--stdio", action="store_true",
                   help="talk on stdin and stdout (the default and only way; editors pass it)")
    p.add_argument("--robot", action="append", metavar="NAME",
                   help="check against this robot plugin's actions and percepts (repeatable; "
                        "default: every installed robot)")
    p.add_argument("--manifest", action="append", metavar="ROBOT.yaml",
                   help="also declare what this robot manifest declares (repeatable)")
    p.set_defaults(func=run)


def run(args) -> int:
    from asaf_bdi.commands.common import UserError, registry_for_checking
    from asaf_bdi.resources import install_hint
    try:
        from asaf_bdi.lsp.server import build
    except ImportError as err:
        raise UserError(f"the language server needs pygls and lsprotocol ({err}); "
                        f"install them with: {install_hint('lsp')}") from None
    server = build(registry_for_checking(args.robot, args.manifest))
    server.start_io()
    return 0
