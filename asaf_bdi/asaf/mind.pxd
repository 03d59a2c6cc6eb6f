# The compiled Robot Mind's types for mind.py (asaf_bdi/compiled.py): the record's list
# of predictions built with a C index; a joint's state and the mind's fields that a
# reading reads and writes, as fields of extension types (any other attribute a mind is
# given goes in its __dict__, as for any Python object); the reading's helpers, the pain
# region and the sensor check as C calls.
cimport cython
from asaf_bdi.asaf.regions cimport pain_region
from asaf_bdi.asaf.special cimport why_special

@cython.locals(i=Py_ssize_t)
cpdef list _predictions(values, times, regions, dangers)

cdef class JointState:
    cdef public object pattern, times, values, last_seq, last_time, region, limits
    cdef public Py_ssize_t special_run, identical_run, warned_run, trusted, velocity_of
    cdef public Py_ssize_t same_tail
    cdef public bint previously_warned
    cdef public object last_cm, taken_as
    cdef public double velocity

cdef class MindCore:
    cdef dict __dict__
    cdef object __weakref__
    cdef public object agent, config, sampling_s, predictor_name, exteroceptive
    cdef public object joints, predictors, actions, completed, _pending
    cdef public object _outputs_seen, _failures_seen, max_cycles, _held_at
    cdef public list _notes
    cdef public Py_ssize_t lag, keep
    cdef public bint _push_joint, _push_predicted, _push_reach, _push_pm_response
    cdef public bint _push_pm_internal, _push_change

    @cython.locals(st=JointState)
    cpdef dict assess(self, joint, seq, time, value, commanded_moving=*)
    cpdef _gap(self, JointState st, seq, time)
    cpdef double _velocity(self, JointState st) except? -1.0
    @cython.locals(dt=double, v=double, last=double, down=double, up=double)
    cpdef _beyond_reach(self, JointState st, double value, double time)
    @cython.locals(same=Py_ssize_t, first=Py_ssize_t, v=double, since=double, stop=double,
                   least=double)
    cpdef _stuck(self, JointState st, double value, double time)
