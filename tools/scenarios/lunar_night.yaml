# A parked rover through a lunar night at the equator (Sinus Medii, 0 N 0 E):
# from two hours before sunset on 2021-04-04 to after sunrise, 15 days of
# simulated time in 1 s steps. The battery starts full; the rover hibernates
# (a survival hotel load); its heaters hold the battery above -5 C while the
# battery lasts. The report says whether the battery survived: thermal.hazards
# (battery below its minimum operating temperature, and when), the battery's
# lowest temperature, the heaters' energy and when the battery ran empty.
name: lunar_night
description: parked rover, equatorial lunar night (354 h), 20 kWh battery, survival hotel load, thermostatic heaters
time:
  epoch_utc: 2021-04-04T21:00:00Z
  step_s: 1
  duration_s: 1296000
loop:
  mode: batch
site:
  lat_deg: 0.0
  lon_deg: 0.0
power:
  enabled: true
  panel:
    max_power_w: 2000
    sun_tracking: false
  battery:
    capacity_kWh: 20
    initial_soc: 1.0
  consumer:
    mass_kg: 3000
    hotel_load_w: 60        # survival mode: receiver, clocks, heater control [assumed]
thermal:
  enabled: true
  avionics:
    dissipation_w: 40       # what is left on of the avionics, inside the hotel load [assumed]
