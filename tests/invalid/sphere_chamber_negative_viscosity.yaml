# A spherical chamber's wall viscosity must not be negative.
# code: negative-viscosity
# culprit: sac
name: sphere
elements:
  src: {type: pressure_source, nodes: [s, ground], P: 8000}
  Rin: {type: resistor, nodes: [s, v], R: 1e6}
  sac: {type: sphere_chamber, nodes: [v, ground], rho: 1e3, thick0: 0.01, radius0: 0.05, eta: -1}  # <-
