;;; asaf-mode.el --- .plan files of asaf-bdi, with its language server  -*- lexical-binding: t; -*-

;; Load it from your init file:  (load "/path/to/asaf-bdi/editors/emacs/asaf-mode.el")
;; It needs `asaf-bdi' on PATH (pip install -e '.[lsp]') and Eglot (built into
;; Emacs 29 and later; M-x package-install RET eglot on Emacs 26-28).

(defvar asaf-mode-keywords
  '("include" "belief" "initial" "goal" "param" "pain" "faulty_region" "awareness_region"
    "plan" "on" "message" "all" "any" "let" "succeed" "fail" "if" "priority" "achieve"
    "retry" "while" "with" "error" "from" "levels" "low" "medium" "high" "cdv" "to"
    "current" "prediction" "special" "and" "or" "not" "true" "false")
  "The keywords of grammar/asaf.lark (the test suite checks this list against it).")

(defvar asaf-mode-syntax-table
  (let ((table (make-syntax-table)))
    (modify-syntax-entry ?# "<" table)
    (modify-syntax-entry ?\n ">" table)
    (modify-syntax-entry ?_ "_" table)
    (modify-syntax-entry ?. "_" table)
    table))

(define-derived-mode asaf-mode prog-mode "ASAF"
  "Major mode for asaf-bdi .plan files."
  :syntax-table asaf-mode-syntax-table
  (setq-local comment-start "# ")
  (setq-local font-lock-defaults
              `(((,(regexp-opt asaf-mode-keywords 'symbols) . font-lock-keyword-face)
                 ("\\_<[a-z][A-Za-z0-9_]*\\(?:\\.[a-z][A-Za-z0-9_]*\\)+\\_>"
                  . font-lock-function-name-face)
                 ("\\_<\\(?:[A-Z][A-Za-z0-9_]*\\|_[A-Za-z0-9_]*\\)\\_>"
                  . font-lock-variable-name-face)))))

(add-to-list 'auto-mode-alist '("\\.plan\\'" . asaf-mode))

(with-eval-after-load 'eglot
  (add-to-list 'eglot-server-programs '(asaf-mode . ("asaf-bdi" "lsp"))))
(add-hook 'asaf-mode-hook #'eglot-ensure)

(provide 'asaf-mode)
;;; asaf-mode.el ends here
