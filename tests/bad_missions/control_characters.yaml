# Control characters in names and labels: an escape sequence and a bell in the name, a
# newline in a label (convert --to dsl would write a line that does not parse).
mission: "red\e[31m\a"
field: demo-8
start: { lane: 1, y_m: 0.0, heading: up }
samples:
  - { row: 3, y_m: 12.0, label: "two\nlines" }
