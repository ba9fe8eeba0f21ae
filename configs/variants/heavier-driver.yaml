# Variant of CLEVER: a heavier driver.
#
# What changes: 30 kg more in the cabin (a 105 kg driver instead of the ~75 kg that Table 1's
# cabin mass is taken to include), which raises the cabin's centre of gravity and moves the
# vehicle's centre of gravity forward, towards the cabin.
# Why try it: the cabin mass and CoG height set the tilting moment (G3, G4 of eqs 31-32) and
# the load transfer across the rear axle; a controller tuned for the paper's driver must still
# work for a heavier one. Everything not written here comes from ../clever.yaml.
# Assumed (not in Table 1): all the values below are this variant's arithmetic, not measured.
# The inertias (I_z, I_c) are kept: how the driver's mass adds to them is not known.

extends: ../clever.yaml
name: CLEVER, heavier driver (+30 kg in the cabin)

lateral:
  m:
    value: 438 kg
    assumed: "Table 1's 408 kg plus a 30 kg heavier driver"
  a:
    value: 1.5312 m
    assumed: >-
      vehicle CoG moved towards the driver: (408 kg x 1.56 m + 30 kg x 1.14 m) / 438 kg, the
      driver's 30 kg taken at the cabin CoG, ac = 1.14 m behind the front axle
  b:
    value: 0.8688 m
    assumed: "L - a with L = 2.4 m unchanged"

cabin:
  m_c:
    value: 280 kg
    assumed: "Table 1's 250 kg plus a 30 kg heavier driver"
  h_c:
    value: 0.6125 m
    assumed: >-
      cabin CoG raised by the driver's extra mass, taken at 0.80 m (a seated torso):
      (250 kg x 0.59 m + 30 kg x 0.80 m) / 280 kg
