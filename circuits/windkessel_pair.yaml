# Two beds fed by one heart-like inflow through a shared aortic resistance: the Windkessel part
# of lib/windkessel.yaml used twice, the left bed with a higher peripheral resistance. Names in
# results are the instance paths: P[left.p], Q[right.Rd], parameters left.Rd, right.C.
name: windkessel_pair
description: one pulsatile inflow into two three-element Windkessel beds (a part used twice)
period: Tc
include: [lib/windkessel.yaml]
parameters:
  HR: 75          # heart rate, beats/min
  Tc: 60 / HR     # cycle length, s
  Tej: 0.3        # ejection time, s
  Qmax: 400       # peak ejection flow, ml/s
  R_ao: 0.02      # shared aortic resistance, mmHg s/ml
  R_left: 2.0     # the left bed's peripheral resistance, mmHg s/ml
signals:
  q_in: "where(t % Tc < Tej, Qmax*sin(pi*(t % Tc)/Tej), 0)"
elements:
  inflow: {type: flow_source, nodes: [ground, root], Q: q_in}
  R_ao:   {type: resistor, nodes: [root, aorta], R: R_ao}
  left:   {type: windkessel, nodes: [aorta], parameters: {Rd: R_left}}
  right:  {type: windkessel, nodes: [aorta], parameters: {C: 1.0}}
