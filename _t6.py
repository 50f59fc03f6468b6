import faulthandler, sys
faulthandler.dump_traceback_later(200, exit=True)
import e2h_netlist as e2h, numpy as np
sys.path.insert(0,'tests')
import test_implicit as T
from conftest import netlist
m=e2h.compile(netlist(T.NO_ROOT), backend="c")
try: m.simulate(t_end=5.0, method="CVODE")
except e2h.NetlistError as e: print(e)
