# The compiled writer's types for db_writer.py (asaf_bdi/compiled.py): a reading's record
# read as dicts (their lookups as C calls, not method calls), the message's flat list
# walked by index.
cimport cython

@cython.locals(pm=dict, out=list, predictions=list, pain=list, p=dict)
cpdef list reading(run_id, dict rec, list trace)

@cython.locals(trace=list, i=Py_ssize_t, n=Py_ssize_t, start=Py_ssize_t, at=Py_ssize_t,
               end=Py_ssize_t, goals=list, steps=list, actions=list, memo=dict)
cpdef tuple rows(list one)

cdef class Outbox:
    cdef public Py_ssize_t send_every, pickle_every, max_uncommitted, queued, committed, n
    cdef public double send_s, since
    cdef public list pending
    cdef public object buf, pickler

    @cython.locals(pending=list)
    cpdef int add(self, run_id, dict rec, list trace) except -1
    cpdef pickle_pending(self)
    cpdef bytes message(self)
    cpdef sent(self)
    cpdef drop(self)
