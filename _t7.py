import e2h_netlist as e2h, time
m=e2h.compile('''
name: expl
elements:
  F: {type: flow_source, nodes: [ground, c], Q: "sqrt(0.5 - t)"}
  C1: {type: capacitor, nodes: [c, ground], C: 1, p0: 1}
  Rg: {type: resistor, nodes: [c, ground], R: 1}
''', backend="c")
t0=time.time()
try: m.simulate(t_end=5.0, method="CVODE")
except e2h.NetlistError as e: print(e)
print(time.time()-t0)
