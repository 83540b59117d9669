"""Programs around the node suite (no node classes, no physics of their own).

* :mod:`~handgrasp_ros.tools.demo`: the main job (``make demo``);
* :mod:`~handgrasp_ros.tools.make_examples`: records the golden example bags and message YAMLs;
* :mod:`~handgrasp_ros.tools.launch_file`: reads ``launch/handgrasp.launch.xml`` without the ROS
  launch packages (the demo starts its processes from it);
* :mod:`~handgrasp_ros.tools.process`: one node in its own process (demo, examples, benchmarks, tests).
"""
