# Eye2Heart with a four-chamber heart: eye2heart.yaml with left and right atria as time-varying
# elastance chambers (lib/heart4.yaml: atrial values and timing from Korakianitis & Shi 2006,
# cited beside each value there) between the venous returns and the atrioventricular valves.
# The circulation, the ophthalmic branch and the eye are the parts of eye2heart.yaml with their
# defaults (the values of eye2heart.yaml), so every name of that model is kept.
#
# No parameter of eye2heart.yaml is retuned: the ventricles, circulation, branch and eye keep
# the one-eye model's values. What the atria add is chosen in lib/heart4.yaml, with the
# reasons there: the two junction resistances between the venous compliances and the atria
# (R_pv_la = R_vc_ra = 0.01 mmHg*s/ml: LA contribution to LV filling 21 % at rest, the
# baseline within the clinical ranges of the validation tables) and the atrial initial
# volumes (v0_LA = 60 ml, v0_RA = 30 ml: 90 ml of blood added with the atria). The periodic
# state then has EDV 114, ESV 46, SV 68 ml, EF 60 %, CO 5.1 l/min, aortic pressure 131/75 mmHg,
# vena cava 4.6 mmHg (tests/test_subcircuits.py checks them against the ranges).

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
