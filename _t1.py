import e2h_netlist as e2h, numpy as np
text='''
name: i
elements:
  S: {type: pressure_source, nodes: [a, ground], P: "10 + 5*sin(t)"}
  R1: {type: resistor, nodes: [a, m], R: 1 + P(m)**2}
  R2: {type: stenosis, nodes: [m, c], R: 0.5, S: 0.2}
  C: {type: capacitor, nodes: [c, ground], C: 1}
  R3: {type: resistor, nodes: [m, ground], R: 2}
  R4: {type: stenosis, nodes: [c, d], R: 0, S: 0.3}
  R5: {type: stenosis, nodes: [d, ground], R: 1, S: -0.01}
  R6: {type: stenosis, nodes: [d, ground], R: 1, S: 0.01}
'''
for b in ("numpy","c"):
    m=e2h.compile(text, backend=b)
    r=m.simulate(t_end=5)
    print(b, r.P['m'][-1], r.P['c'][-1], r.P['d'][-1], r.stats['nfev'], r.stats['njev'])
import numpy as np
m1=e2h.compile(text); m2=e2h.compile(text, backend="c")
y=np.array([3.0]); c=m1.resolve()[1].tolist()
print(m1.functions.rhs(1.0,y,c), m2.functions.rhs(1.0,y,c), m1.functions.jac_values(1.0,y,c), m2.functions.jac_values(1.0,y,c))
h=1e-6
print((m1.functions.rhs(1.0,y+h,c)-m1.functions.rhs(1.0,y-h,c))/(2*h))
