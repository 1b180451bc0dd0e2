"""The ground station: a MAVLink client of one vehicle (client), the hauv-gcs command line
(cli), parameter files, tlog summaries and plots, and our mode names for MAVProxy. It imports
only hauv, params and pymavlink: it ships without the autopilot and the sim."""
