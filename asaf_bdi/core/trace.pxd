# The compiled trace's types for trace.py (asaf_bdi/compiled.py): the loop that formats a
# record's flat entries, with its index as a C integer, and the memo's helpers as C calls.
cimport cython

cpdef _literal(dict memo, state, name, args)

cpdef _event_text(event, dict memo)

@cython.locals(i=Py_ssize_t, n=Py_ssize_t, k=Py_ssize_t, code=Py_ssize_t, c_change=Py_ssize_t,
               c_step=Py_ssize_t, c_event=Py_ssize_t, c_percept=Py_ssize_t, c_adopted=Py_ssize_t,
               c_selected=Py_ssize_t, c_finished=Py_ssize_t)
cpdef _fill(dict d, list flat, dict memo)

# where an agent's fused loop writes its cycles' records in place: its fields are read and
# written at every cycle of a traced run
cdef class InPlace:
    cdef public list entries, held
    cdef public object starts
    cdef public Py_ssize_t open_at

    cpdef list take(self)
