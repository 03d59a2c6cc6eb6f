-- asaf-bdi's language server for .plan files in Neovim (0.7 and later).
-- Load it from your init.lua:  dofile("/path/to/asaf-bdi/editors/nvim/asaf.lua")
-- or copy it there. It needs `asaf-bdi` on PATH (pip install -e '.[lsp]').

if vim.fn.has("nvim-0.8") == 1 then
  vim.filetype.add({ extension = { plan = "asaf" } })
else  -- Neovim 0.7 reads vim.filetype.add only with do_filetype_lua set
  vim.cmd("autocmd BufRead,BufNewFile *.plan setfiletype asaf")
end

local config = {
  name = "asaf-bdi",
  cmd = { "asaf-bdi", "lsp" },
  root_dir = vim.fn.getcwd(),  -- includes resolve against each file's own folder
}
local client_id = nil  -- Neovim 0.7 has no vim.lsp.start: one client, attached per buffer

vim.api.nvim_create_autocmd("FileType", {
  pattern = "asaf",
  callback = function(args)
    vim.bo[args.buf].commentstring = "# %s"
    if vim.lsp.start then
      vim.lsp.start(config, { bufnr = args.buf })
    else
      client_id = client_id or vim.lsp.start_client(config)
      vim.lsp.buf_attach_client(args.buf, client_id)
    end
  end,
})
