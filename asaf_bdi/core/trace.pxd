# The compiled trace's types for trace.py (asaf_bdi/compiled.py): the loop that formats a
# record's flat entries, with its index as a C integer, and the memo's helpers as C calls.
cimport cython

cpdef _literal(dict memo, state, name, args)

cpdef _event_text(event, dict memo)

@cython.locals(i=Py_ssize_t, n=Py_ssize_t, k=Py_ssize_t)
cpdef _fill(dict d, list flat, dict memo)
