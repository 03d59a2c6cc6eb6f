# The compiled core's types for agent.py (asaf_bdi/compiled.py): the fields the cycle's
# fused loop reads and writes at every percept, and its locals. Any other attribute an
# agent is given (plugins set some) goes in its __dict__, as for any Python object.
cimport cython
from asaf_bdi.core.intentions cimport Intention
from asaf_bdi.core.trace cimport InPlace

cdef class Agent:
    cdef dict __dict__
    cdef object __weakref__
    cdef public object inbox, feedback, runnable, events, egpq, waiting
    cdef public object _fused, _deliver, _in_place, _trace, _facts
    cdef public list _rec  # the flat list the cycle's record's beliefs go to, or None
    cdef public object name, time, beliefs, executor, pairs_on
    cdef public object cycle_no, _seq, _next_intention, belief_version, _reassessed
    cdef public object _trace_beliefs, trace_queue

    @cython.locals(intention=Intention, n=Py_ssize_t, traced=bint, beliefs_traced=bint,
                   rec=list, brec=list, in_place=InPlace, flat=list, head=Py_ssize_t)
    cpdef run_until_idle(self, max_cycles=*)
