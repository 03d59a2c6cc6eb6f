# The compiled Robot Mind's types for mind.py (asaf_bdi/compiled.py): the record's list
# of predictions built with a C index.
cimport cython

@cython.locals(i=Py_ssize_t)
cpdef list _predictions(values, times, regions, dangers)
