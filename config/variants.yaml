# Hand variants of the design study (`handgrasp study`): a base hand plus named changes.
# SI units. Fields of a variant (every one optional):
#   scale: every length of the base hand x scale (palm, finger bases, links, collision radii, the
#          cable's wrist lever arm and full-fold excursion); palm mass x scale^3; angles unchanged
#   mu: fingertip friction on the object (0.3 bare PLA .. 0.8 rubber tips); default: the study's --mu
#   full_fold_excursion: m of cable pulled for s = 0 -> 1, after scale. It trades pull against
#          wrist motion: T_i = tau_s / (dx/ds), wrist angle = s (dx/ds) / wrist_lever_arm
#   link_lengths: {finger: [m, ...]} after scale;  cam_multipliers: {finger: [ratio, ...]}
#   description: free text
# Each variant is validated like raptor_hand.yaml (a bad field is refused, named).
base: raptor_hand.yaml

variants:
  s0.8_pla:   {scale: 0.8, mu: 0.3, description: "child size, bare PLA tips"}
  s0.8_rubber: {scale: 0.8, mu: 0.8, description: "child size, rubber tips"}
  s1.0_pla:   {scale: 1.0, mu: 0.3, description: "Raptor of Hwang 2025, bare PLA tips"}
  s1.0_rubber: {scale: 1.0, mu: 0.8, description: "Raptor of Hwang 2025, rubber tips"}
  s1.2_pla:   {scale: 1.2, mu: 0.3, description: "teen size, bare PLA tips"}
  s1.2_rubber: {scale: 1.2, mu: 0.8, description: "teen size, rubber tips"}
  s1.4_pla:   {scale: 1.4, mu: 0.3, description: "adult size, bare PLA tips"}
  s1.4_rubber: {scale: 1.4, mu: 0.8, description: "adult size, rubber tips"}
  s1.0_rubber_long_cable:
    scale: 1.0
    mu: 0.8
    full_fold_excursion: 0.026
    description: "Raptor, rubber tips, 30 % more cable per fold: less pull, more wrist flexion"
