"""gyrocart: host toolchain for a gyroscopically stabilized single-track cart.

Subpackages:
  gyrocart.model     the paper's plant: cart files, nonlinear dynamics, linear analysis, gain design
  gyrocart.protocol  the serial protocol: frames, messages, parameter descriptions, the EEPROM record
  gyrocart.device    talking to the cart over its serial link: client, parameters, stream, backup
  gyrocart.tool      the tuner's commands (`gyrocart --port PORT <command>`) over gyrocart.device
  gyrocart.hil       hardware-in-the-loop: the firmware ELF on simavr against the plant (`gyrocart sim`)
  gyrocart.campaign  robustness campaigns: many HIL or model runs over the cart's uncertainty (Dask)
  gyrocart.identify  identification: experiments through the firmware, the model fitted, the cart file written
  gyrocart.bench     the benchmark (`make bench`): cycles, footprint, HIL and serial speed of the ELF

Modules: gyrocart.cli (the `gyrocart` command), errors and exits (one-line errors and their
exit statuses), optvalues, ranges, outpaths, tomlfile, helptext (shared by the commands).
"""

__version__ = "0.1.0"
