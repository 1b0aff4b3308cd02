# The paper's landing scenario (Xu, Chen, Bai, Sensors 2021). Table 1 values are marked;
# everything else is unstated in the paper and chosen as docs/paper-notes.md explains.
lander:
  wet_mass: 1700.0          # m0, Table 1
  fuel_mass: 300.0          # unstated; ~150 kg is burned in a typical landing
  size: [3.0, 3.0, 1.0]     # a x b x c, Table 1 (c along z_b), for Eq. (9)
  isp: 225.0                # Table 1
  g0: 9.80665               # standard gravity in Eq. (8)
  t_min: 1080.0             # Table 1
  t_max: 2880.0             # Table 1
  arm: 2.0                  # L, Table 1
  cant_deg: 27.0            # phi, Table 1
  azimuths_deg: [180.0, 240.0, 300.0, 0.0, 60.0, 120.0]   # reproduces the columns of Eqs. (2)-(3)
world:
  gravity: 3.7114           # Mars
sim:
  dt: 0.2                   # Ts, Table 1
  substeps: 1               # RK4 steps per Ts
  t_final: 50.0             # Tf, Table 1
  timeout: truncate         # reaching Tf: truncate (values bootstrap) or fail (terminated, charged eta); unstated
wind:                       # Section 2.1 names wind as a disturbance; the model is ours
  enabled: true
  steady_force: 20.0        # N, each horizontal component uniform in +-20
  gust_amplitude: 10.0      # N per gust component
  gust_period: [4.0, 20.0]  # s
  gust_components: 3
reference:                  # Eq. (31)
  mode: guidance
  k_v1: 20.0                # Table 1
  k_v2: 20.0                # Table 1
  h1: 50.0                  # unstated
  r1: [0.0, 0.0, -50.0]     # unstated; below ground so the field reaches h = 0 in finite time
  r2: [0.0, 0.0, -30.0]     # unstated; touchdown reference speed 30/20 = 1.5 m/s
  velocity: [0.0, 0.0, 0.0] # used only by mode: constant
reward:                     # Eqs. (30)-(36), signed; unstated in the paper
  goal: 200.0               # lambda
  velocity: -0.2            # beta, per m/s of |v - v_ref|
  crash: -100.0             # eta
  fuel: -0.1                # alpha, per kg/s of mass flow
  constant: 1.5             # kappa: keeps a surviving step worth more than a crash
observation:                # Eq. (38) as printed; Section 3.2 also names position (docs/paper-notes.md)
  position: false           # append r / position_scale
  position_scale: 100.0     # m
  mass: false               # append the fuel fraction left
limits:                     # Eqs. (30) and (33); unstated in the paper
  touchdown_speed: 2.0      # v_lim, m/s
  touchdown_attitude_deg: 10.0
  touchdown_yaw_deg: null   # no yaw limit: the layout has no yaw torque (Eq. 3)
  touchdown_rate: 0.2       # omega_lim, rad/s
  crash_attitude_deg: 30.0
initial:                    # unstated except the dv_body ranges (Table 1)
  position_low: [-100.0, -100.0, 250.0]
  position_high: [100.0, 100.0, 350.0]
  dv_body_low: [-3.0, -3.0, -12.0]    # Table 1
  dv_body_high: [3.0, 3.0, 5.0]       # Table 1
  roll_pitch_deg: 5.0
  yaw_deg: 180.0
  rate: 0.01
