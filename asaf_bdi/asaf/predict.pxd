# The compiled predictor's types for predict.py (asaf_bdi/compiled.py): the straight line
# of predictions in C doubles (the same IEEE arithmetic as Python's floats).
cimport cython

@cython.locals(j=Py_ssize_t)
cpdef _line(double d_k, double t_k, double step, double dt, Py_ssize_t horizon)
