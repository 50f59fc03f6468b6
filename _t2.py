import e2h_netlist as e2h, numpy as np
exec(open('_t1.py').read().split("for b in")[0])
m=e2h.compile(text)
print(m.equations.blocks)
c=m.resolve()[1].tolist()
f=m.functions
for k,(step, first, n) in enumerate(f.blocks):
    z=[0.0]*f.nz
    print(k, first, n, step(0.0,[0.0],c,z))
