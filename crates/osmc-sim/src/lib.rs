//! Closed-loop simulation of the OSMC controllers (filled by the simulator issue).
