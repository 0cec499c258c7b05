# Measured state of one thruster drive.

# status bits
uint32 STATUS_READY=1      # drive powered and ready
uint32 STATUS_RUNNING=2    # propeller turning under control
uint32 FAULT_DRIVE=256     # drive reported a fault
uint32 FAULT_COMM=512      # no or bad answer from the drive (Modbus/RS422 link)
uint32 FAULT_OVERLOAD=1024 # current/torque limit reached
uint32 FAULT_DEAD=2048     # thruster failed (failure case), produces no thrust

string name                # thruster name as in the vessel file
float64 rpm                # measured propeller shaft speed [rpm]
float64 azimuth_rad        # measured thrust direction beta [rad], from body +x towards +y (port)
uint32 status              # bitwise OR of the constants above
