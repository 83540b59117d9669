# An object params file for the launch file's `object` argument (or --params-file after
# config/handgrasp.yaml): a 5 x 9 x 5 cm box of water density under the palm.
# Keys left out keep config/handgrasp.yaml's values; write vectors as floats.
/**:
  ros__parameters:
    shape: box
    size: [0.05, 0.09, 0.05]       # m
    radius: 0.0                    # not a cylinder: clear the shared file's radius and length
    length: 0.0
    mass: 0.0                      # kg; 0 = density x volume
    density: 1000.0                # kg/m^3
    position: [0.04, 0.0, -0.035]  # m, palm frame
    orientation_rpy: [0.0, 0.0, 0.0]
    name: box
