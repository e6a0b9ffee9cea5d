# Mode A at 1500 rpm demanded engine speed (Table 6.1, row 1500); the route is mode_a.yaml's.
extends: mode_a
name: mode_a_1500
parameters:
  rpm: 1500
thesis: {table: "6.1", row: "1500"}
