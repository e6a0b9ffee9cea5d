# Working environment of the machine, set by a scenario driver or the user.
# Units: SI (REP 103).

std_msgs/Header header
float64 slope                       # [rad] road slope, positive = uphill in the forward direction; |slope| <= the plant's
                                    # body.max_slope_rad (0.4) and a slope the machine can stand on with this payload on
                                    # this surface (mwm_plant limits.check_environment), else the message is rejected
string surface                      # terrain name from the plant's surface table, e.g. "field_path_dry", "asphalt_dry", "ice"
float64 rolling_resistance          # [1] rolling resistance coefficient f_r override; < 0 = use the surface's value
float64 loading_force               # [N] loading (digging) force against the direction of travel, >= 0
float64 payload_mass                # [kg] payload carried, 0 .. the plant's body.max_payload_kg (2500)
string faults                       # the scenario's faults active at this stamp, 'TARGET.MODE[=VALUE]' joined by ';'
                                    # ('' = none); the plant adds those injected at run time (mwm_common.faults)
