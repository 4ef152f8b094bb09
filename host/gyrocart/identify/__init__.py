"""Identification: measure the cart through the firmware and write its cart file.

`gyrocart identify` (cli.py) runs the experiments (run.py: what is sent, what the person
holds), fits the project's own model to what they recorded (gimbal.py, flywheel.py,
fitting.py) and writes the prior cart file with the fitted values and their uncertainties
in it (mapping.py, cartfile.py).  docs/identify.md: what each experiment can determine.
"""
