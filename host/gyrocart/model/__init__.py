"""The paper's plant model of the gyro cart (see docs/model.md).

Modules, one job each:
  cart      read and check cart TOML files, derive k1..k10       load_cart(path) -> Cart
  dynamics  eq (13)-(14), (21)-(22) as closed-form accelerations  make_accel, make_rhs, simulate
  motor     brushed DC motor + LMD18201 bridge (averaged PWM)    output_torque, motor_damping, ...
  sensors   encoders, tilt sensor                                count, quadrature
  plant     the HIL plant: fixed-step RK4 with motors and sensors Plant(cart).step(...)
  closedloop the paper's law through the motors at a 1 ms hold    run(cart, gains, x0, duration)
  compensation gimbal friction compensation, SI, as the firmware Compensation(dither=0.2)
  comp_args the compensation's command-line options (--ff-coulomb ...)  add_compensation_options
  linear    corrected linear model, paper's conditions, exact test    analyze, is_stable, kphi_window, ...
  design    pole placement / LQR gains checked by the exact test place, lqr
  figures   Figures 3-7 from the nonlinear model                 make_figures
  bench     measured speed figures                               run()
  cli       `gyrocart model ...`
"""

from .cart import SCALED_CART, Cart, load_cart, parse_cart
from .gains import Gains
from .plant import Plant

__all__ = ["SCALED_CART", "Cart", "Gains", "Plant", "load_cart", "parse_cart"]
