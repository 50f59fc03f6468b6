import e2h_netlist as e2h, time, sys
sys.path.insert(0,'tests')
import test_implicit as T
from conftest import netlist
m=e2h.compile(netlist(T.NO_ROOT), backend=sys.argv[1])
t0=time.time()
try: m.simulate(t_end=5.0, method=sys.argv[2])
except e2h.NetlistError as e: print(e)
print(time.time()-t0)
