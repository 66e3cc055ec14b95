dataset: d
output: o
