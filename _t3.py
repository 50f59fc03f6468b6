import e2h_netlist as e2h
text='''
name: fold
elements:
  F: {type: flow_source, nodes: [ground, a], Q: "t"}
  ST: {type: stenosis, nodes: [a, c], R: 1, S: -0.1}
  C: {type: capacitor, nodes: [c, ground], C: 1}
  Rc: {type: resistor, nodes: [c, ground], R: 1}
'''
for b in ("numpy", "c"):
    m=e2h.compile(text, backend=b)
    for meth in ("BDF","CVODE"):
        try: m.simulate(t_end=10, method=meth)
        except e2h.NetlistError as e: print(b, meth, e.issues[0].code, e)
import numpy as np
m=e2h.compile(text)
c=m.resolve()[1].tolist()
f=m.functions
print(m.program.output_names)
for y in (4.0, 4.9, 5.0, 5.2):
    try:
        print(y, f.outputs(np.array([5.01]), np.array([[y]]), c)[:, 0])
    except Exception as e: print(repr(e))
