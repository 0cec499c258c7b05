"""ament_python build of dp_nodes (colcon runs this; the pure packages install with pip -e instead)."""

from setuptools import find_packages, setup

PACKAGE = "dp_nodes"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # the graph config lives beside the nodes; needed by a build without --symlink-install
    package_data={f"{PACKAGE}.config": ["*.yaml", "scenarios/*.yaml"], f"{PACKAGE}.panel": ["page.html"],
                  f"{PACKAGE}.thesis": ["*.yaml"]},
    data_files=[
        # ament index marker: lets ament_index_python find the package by name
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="dp-stand maintainers",
    maintainer_email="maintainers@dp-stand.example.org",
    description="rclpy nodes of the dp-stand graph",
    license="Apache-2.0",
    # one console script per node, added with the nodes: "name = dp_nodes.module:main"
    entry_points={"console_scripts": []},
)
