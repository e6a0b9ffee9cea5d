# Mode A at 1800 rpm demanded engine speed (Table 6.1, row 1800); the route is mode_a.yaml's.
extends: mode_a
name: mode_a_1800
parameters:
  rpm: 1800
thesis: {table: "6.1", row: "1800"}
