# The compiled reflex's types for reflex.py (asaf_bdi/compiled.py): the worst-case travel,
# the reach and the velocity in C doubles (the same IEEE arithmetic as Python's floats),
# found at every reading of the protective profile; the pain region as a C call.
cimport cython
from asaf_bdi.asaf.regions cimport pain_region

@cython.locals(v=double, t_top=double)
cpdef double worst_travel(double speed_now, double acceleration, double top_speed,
                          double within) except? -1.0

@cython.locals(n=Py_ssize_t, i=Py_ssize_t, t_end=double, dt=double)
cpdef double velocity(times, values, double window_s, end=*) except? -1.0

cpdef tuple span(double value, double v, bounds, double within, double slack)

@cython.locals(within=double, down=double, up=double, r_up=int, r_down=int)
cpdef reach(double value, double v, bounds, double period_s, region)
