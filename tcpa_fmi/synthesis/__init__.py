"""Controller design from the models: IMC and feedforward (``imc``), 2-DOF PID pole placement (``pole_placement``)."""
