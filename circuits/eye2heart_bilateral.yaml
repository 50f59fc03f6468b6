# Eye2Heart with both eyes: the one-eye model (eye2heart.yaml) with a second ophthalmic branch
# and a second eye, each eye with its own intraocular pressure (IOP_left, IOP_right) and
# retrolaminar tissue pressure (RLTp_left, RLTp_right), as the paper's future work proposes for
# unilateral disease such as glaucoma in one eye.
#
# Built from the parts in lib/ (docs/subcircuits.md): the heart and the circulation keep their
# names (prefix ""), so P[aorta], Q[aortic_valve], V[LV] are as in eye2heart.yaml; each branch
# and each eye is a prefixed instance: left_eye.R_cra1a is the left CRA segment 1a, its flow
# Q[left_eye.R_cra1a] the left CRA flow, Q[left_eye.R_crv2b] the left CRV flow. Every value is
# the part's default (the values of eye2heart.yaml) unless bound here.
#
# Two eyes draw twice the ocular flow of one from the aorta; that flow is about 1 % of the
# cardiac output, so the systemic pressures move by a fraction of a percent.

name: eye2heart_bilateral
description: >-
  Eye2Heart closed loop with both eyes: Avanzolini 1988 heart and circulation, two
  aorta-to-eye / eye-to-vena-cava branches, each with a Guidoboni 2014 retina and its own IOP
  and RLTp.
ground: ground
period: Tc

include: [lib/heart.yaml, lib/circulation.yaml, lib/ophthalmic.yaml, lib/eye.yaml]

parameters:
  IOP_left: 15                  # mmHg; left intraocular pressure (the one-eye model's IOP)
  IOP_right: 15                 # mmHg; right intraocular pressure
  RLTp_left: 7                  # mmHg; left retrolaminar tissue pressure (the one-eye model's RLTp)
  RLTp_right: 7                 # mmHg; right retrolaminar tissue pressure

elements:
  heart:        {type: heart, prefix: "", nodes: [pv, aorta, vc, pa]}
  circulation:  {type: circulation, prefix: "", nodes: [aorta, vc, pa, pv]}
  left_branch:  {type: ophthalmic_branch, nodes: [aorta, vc, left_a2e2, left_e2v1]}
  left_eye:     {type: eye, nodes: [left_a2e2, left_e2v1], parameters: {IOP: IOP_left, RLTp: RLTp_left}}
  right_branch: {type: ophthalmic_branch, nodes: [aorta, vc, right_a2e2, right_e2v1]}
  right_eye:    {type: eye, nodes: [right_a2e2, right_e2v1], parameters: {IOP: IOP_right, RLTp: RLTp_right}}

# The one-eye model's variant H1 (a fit, not a source; see eye2heart.yaml), for both eyes.
variants:
  H1:
    description: >-
      Alternative venous-outflow resistances fitted to the paper's retinal results (docs/eye2heart-model.md
      section 8), in both eyes. A fit, not a source.
    parameters: {left_eye.R_crv2b: 1.35e+3, left_eye.R_crvout1: 8165.8035,
                 left_eye.R_crvout2: 8165.8035, right_eye.R_crv2b: 1.35e+3,
                 right_eye.R_crvout1: 8165.8035, right_eye.R_crvout2: 8165.8035}
