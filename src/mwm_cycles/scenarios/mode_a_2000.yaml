# Mode A at 2000 rpm demanded engine speed (Table 6.1, row 2000); the route is mode_a.yaml's.
extends: mode_a
name: mode_a_2000
parameters:
  rpm: 2000
thesis: {table: "6.1", row: "2000"}
