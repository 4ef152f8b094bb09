"""gyrocart: host toolchain for a gyroscopically stabilized single-track cart.

Subpackages:
  gyrocart.model     the paper's plant: cart files, nonlinear dynamics, linear analysis, gain design
  gyrocart.cli       the `gyrocart` command
"""

__version__ = "0.1.0"
