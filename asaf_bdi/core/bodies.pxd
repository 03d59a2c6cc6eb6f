# The compiled core's types for bodies.py (asaf_bdi/compiled.py): an instruction's fields.
cdef class Leaf:
    cdef public int kind
    cdef public object guard, pos, a, b, c, text, gfail, at
    cdef public Py_ssize_t s, f
