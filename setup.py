from glob import glob

from setuptools import Extension, find_packages, setup

package_name = "handgrasp_ros"

NODES = {
    "cable_node": "handgrasp_ros.nodes.cable_node:main",
    "kinematics_node": "handgrasp_ros.nodes.kinematics_node:main",
    "contact_node": "handgrasp_ros.nodes.contact_node:main",
    "grasp_node": "handgrasp_ros.nodes.grasp_node:main",
    "rerun_node": "handgrasp_ros.nodes.rerun_node:main",
    "grasp_planner_node": "handgrasp_ros.nodes.grasp_planner_node:main",
    "bag_player": "handgrasp_ros.nodes.bag_player:main",
    "bag_recorder": "handgrasp_ros.nodes.bag_recorder:main",
}

# The compiled first-contact search (contacts/_geometry.c, plain C and the CPython API).
# optional: without a C compiler the package installs anyway and runs the same search in Python.
ADVANCE = Extension(
    "handgrasp_ros.contacts._geometry",
    ["handgrasp_ros/contacts/_geometry.c"],
    extra_compile_args=["-O2", "-std=c99"],
    optional=True,
)
# Lawson-Hanson NNLS for the grasp analysis' small QPs (grasp/_nnls.c; scipy's runs without it).
NNLS = Extension(
    "handgrasp_ros.grasp._nnls",
    ["handgrasp_ros/grasp/_nnls.c"],
    extra_compile_args=["-O2", "-std=c99"],
    optional=True,
)

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["tests", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.xml")),
        ("share/" + package_name + "/urdf", glob("urdf/*.urdf")),
        ("share/" + package_name + "/msg_examples", glob("msg_examples/*.yaml")),
        # YCB collision meshes and masses (CC BY 4.0): ycb: objects resolve against share/.../data/ycb
        ("share/" + package_name + "/data/ycb", glob("data/ycb/LICENSE*") + glob("data/ycb/README*")),
    ]
    + [("share/" + package_name + "/" + d, sorted(glob(d + "/*"))) for d in sorted(glob("data/ycb/Ycb*"))],
    install_requires=["setuptools"],
    ext_modules=[ADVANCE, NNLS],
    zip_safe=False,
    maintainer="handgrasp_ros developers",
    maintainer_email="handgrasp@example.org",
    description="Kinematics, contacts, grasp forces and cable tension of a body-powered prosthetic hand.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"], "ray": ["ray==2.60.0"]},  # ray: handgrasp study --engine ray
    entry_points={
        "console_scripts": [f"{name} = {target}" for name, target in NODES.items()]
        + ["handgrasp = handgrasp_ros.cli.main:main"],
    },
)
