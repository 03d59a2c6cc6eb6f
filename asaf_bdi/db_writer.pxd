# The compiled writer's types for db_writer.py (asaf_bdi/compiled.py): a reading's record
# read as dicts (their lookups as C calls, not method calls), the message's flat list
# walked by index.
cimport cython

@cython.locals(pm=dict, out=list, predictions=list, pain=list, p=dict)
cpdef list reading(run_id, dict rec, list trace)

@cython.locals(trace=list, i=Py_ssize_t, n=Py_ssize_t, start=Py_ssize_t, at=Py_ssize_t,
               end=Py_ssize_t, goals=list, steps=list, actions=list, memo=dict)
cpdef tuple rows(list one)
