import e2h_netlist as e2h, time, sys, numpy as np
sys.path.insert(0,'tests')
import test_implicit as T
from conftest import netlist
m=e2h.compile(netlist(T.NO_ROOT), backend="c")
c=m.resolve()[1].tolist()
for t in (0.3, 0.49, 0.51, 0.6):
    t0=time.time()
    try: print(t, m.functions.rhs(t, np.array([1.0]), c))
    except Exception as e: print(t, repr(e))
    print(time.time()-t0, m.functions.last_failure)
print(m.functions.outputs(np.array([0.51]), np.array([[1.0]]), c))
