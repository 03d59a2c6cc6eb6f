# The compiled regions' types for regions.py (asaf_bdi/compiled.py): a value's pain region
# found in C doubles, for every prediction of every reading.
cimport cython

@cython.locals(m=double)
cpdef int pain_region(double x, region) except? -1
