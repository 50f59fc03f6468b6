import cProfile, pstats, e2h_netlist as e2h
p = "e2h_netlist/studies/eye2heart/personalise.yaml"
e2h.calibrate(p, workers=1, report=False)
cProfile.run("e2h.calibrate(p, workers=1, report=False)", "/tmp/prof.out")
s = pstats.Stats("/tmp/prof.out"); s.sort_stats("cumulative").print_stats(25)
