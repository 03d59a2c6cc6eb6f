# The compiled sensor checks' types for special.py (asaf_bdi/compiled.py): the check of
# every reading callable from the compiled Robot Mind as a C function.
cpdef why_special(value, time, last_value, last_time, limits, commanded_moving=*,
                  identical_run=*, double noise=*)
