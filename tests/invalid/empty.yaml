# Nothing but a comment.
# code: empty-netlist
# culprit: -
# line: 1
