# A three-element Windkessel (Westerhof) as a part: a characteristic resistance into a
# compliance drained by a peripheral resistance to ground. Its one port is the inlet.
subcircuits:
  windkessel:
    ports: [inlet]
    parameters:
      Rp: 0.05      # proximal (characteristic) resistance, mmHg s/ml
      Rd: 1.0       # distal (peripheral) resistance, mmHg s/ml
      C: 1.5        # arterial compliance, ml/mmHg
    elements:
      Rp: {type: resistor, nodes: [inlet, p], R: Rp}
      Cw: {type: capacitor, nodes: [p, ground], C: C, p0: 80}
      Rd: {type: resistor, nodes: [p, ground], R: Rd}
