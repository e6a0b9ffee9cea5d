# Mode A at 2200 rpm demanded engine speed (Table 6.1, row 2200); the route is mode_a.yaml's.
extends: mode_a
name: mode_a_2200
parameters:
  rpm: 2200
thesis: {table: "6.1", row: "2200"}
