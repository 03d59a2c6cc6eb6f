# The compiled core's types for intentions.py (asaf_bdi/compiled.py): the fields of goal
# failures, frames, intentions and the executor, and the locals of Executor.step.
cimport cython
from asaf_bdi.core.bodies cimport Leaf

cdef class GoalFailure:
    cdef public object kind, message, action, where, cause

cdef class Frame:
    cdef public object sig, args, plan, info, handles, error, _text
    cdef public list code, env
    cdef public Py_ssize_t pc
    cdef public int attempts

cdef class Intention:
    cdef public object id, waiting, goal, failure, checked
    cdef public list frames
    cdef public int achieving

cdef class Executor:
    cdef public object agent, goals, _goal_facts
    cdef public bint maintains

    @cython.locals(frames=list, ops=int, frame=Frame, pc=Py_ssize_t, instr=Leaf, kind=int,
                   code=list, env=list, watch=bint)
    cpdef step(self, Intention intention, list rec)

    @cython.locals(frames=list)
    cpdef adopt(self, Intention intention, sig, args, list rec, handles=*)

    @cython.locals(env=list)
    cpdef _act(self, Intention intention, Frame frame, Leaf instr, list rec)


cpdef _trace_step(list rec, Intention intention, Frame frame, instr)


@cython.locals(instr=Leaf)
cpdef _advance(Frame frame, bint ok)
