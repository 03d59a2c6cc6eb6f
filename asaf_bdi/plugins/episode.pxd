# The compiled episode loop's types for episode.py (asaf_bdi/compiled.py): the loop and a
# reading's bookkeeping as C calls, a mind's member as an extension type whose counts
# and dicts the loop reads and writes as fields, and a record as a dict.
cimport cython
from asaf_bdi.core.trace cimport InPlace

cpdef stiffenings(dict first, dict rec, dict stiffening)

cdef class _Member:
    cdef public object mind, agent, brain, plan, program, run_id, halted_seq
    cdef public list records, others, failures, said
    cdef public dict first, levels, smp, joints, series
    cdef public InPlace kept  # a TraceRecorder's store: the cycles' records of the reading
    cdef public Py_ssize_t n_special, n_failures, n_countered
    cdef public bint warned

    @cython.locals(alerts=list, levels=dict, first=dict, failed=list, pm=dict)
    cpdef take(self, dict rec, bint is_main, dict stiffening, bint keep)

@cython.locals(m=_Member, lead=_Member, society=bint, by_name=dict)
cpdef _loop(env, list members, db, on_record, on_progress, bint keep)
