# Rescue Vessel with its power plant: the worked example of a power-limited failure case
# (README, "Power plant"). Hull and thrusters are the Rescue Vessel's (base file).
# ASSUMPTION: the dissertation gives no power plant for the RV. This one is a typical diesel-
# electric DP-2 plant, sized for this example: two switchboards with an open bus-tie (the split
# that rescue_vessel.yaml's failure groups assume), two 1000 kW generator sets on each, 200 kW of
# hotel load on each board. The port board feeds Thr1, Thr3 and Thr4 (3105 kW of thrusters), the
# starboard board Thr2 and Thr5 (2225 kW), so each board alone is power-limited.
base: rescue_vessel.yaml
power_plant:
  reserve_fraction: 0.10        # DNV-ST-0111 3.12.3-4: kept for hotel and other consumers
  switchboards:
    - {name: SB_port, description: "690 V main switchboard, port"}
    - {name: SB_stbd, description: "690 V main switchboard, starboard"}
  bus_ties:
    - {between: [SB_port, SB_stbd], closed: false}
  generators:
    - {name: DG1, switchboard: SB_port, rated_kw: 1100}
    - {name: DG2, switchboard: SB_port, rated_kw: 1100}
    - {name: DG3, switchboard: SB_stbd, rated_kw: 1100}
    - {name: DG4, switchboard: SB_stbd, rated_kw: 1100}
  consumers:
    - {name: hotel_port, switchboard: SB_port, power_kw: 200}
    - {name: hotel_stbd, switchboard: SB_stbd, power_kw: 200}
  feeds:
    Thr1: SB_port
    Thr2: SB_stbd
    Thr3: SB_port
    Thr4: SB_port
    Thr5: SB_stbd
failure_groups:
  - {name: port_switchboard, switchboards: [SB_port]}
  - {name: starboard_switchboard, switchboards: [SB_stbd]}
