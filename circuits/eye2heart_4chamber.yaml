# Eye2Heart with a four-chamber heart: eye2heart.yaml with left and right atria as time-varying
# elastance chambers (lib/heart4.yaml: atrial values and timing from Korakianitis & Shi 2006,
# cited beside each value there) between the venous returns and the atrioventricular valves.
# The circulation, the ophthalmic branch and the eye are the parts of eye2heart.yaml with their
# defaults (the values of eye2heart.yaml), so every name of that model is kept.
#
# Retuned here, with the reason (a parameter defined below is this netlist's; the parts'
# defaults stand for everything else): see the parameters section.

name: eye2heart_4chamber
description: >-
  Eye2Heart closed loop with a four-chamber heart: Avanzolini 1988 ventricles and circulation,
  Korakianitis & Shi 2006 atria, the aorta-to-eye branch and the Guidoboni 2014 retina.
ground: ground
period: Tc

include: [lib/heart4.yaml, lib/circulation.yaml, lib/ophthalmic.yaml, lib/eye.yaml]

elements:
  heart:       {type: heart4, prefix: "", nodes: [pv, aorta, vc, pa]}
  circulation: {type: circulation, prefix: "", nodes: [aorta, vc, pa, pv]}
  ophthalmic:  {type: ophthalmic_branch, prefix: "", nodes: [aorta, vc, a2e2, e2v1]}
  eye:         {type: eye, prefix: "", nodes: [a2e2, e2v1]}
