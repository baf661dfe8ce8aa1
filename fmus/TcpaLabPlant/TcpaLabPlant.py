"""TcpaLabPlant FMU: the virtual bench of tcpa_fmi.models.lab_plant."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.fmu.slave import ModelSlave as Fmi2Slave
from tcpa_fmi.models import lab_plant


class TcpaLabPlant(Fmi2Slave):
    """Nonlinear thermal + mechanical TCPA with coil contact and seeded sensor noise (SPEC 1.2)."""

    interface = interfaces.load("TcpaLabPlant")
    params_class = lab_plant.LabPlantParams

    def prepare(self, params):
        self._n_sub = {}

    def restart(self):
        self._rng = lab_plant.make_rng(self._params)
        self._x = lab_plant.initial_state(self._params, self._rng)

    def outputs(self):
        x = self._x
        self.y, self.y_true, self.T = lab_plant.lab_output(self._params, x)
        self.dT, self.y_dot = x.dT, x.y_dot

    def advance(self, current_time, step_size):
        if step_size not in self._n_sub:
            self._n_sub[step_size] = lab_plant.substeps(self._params, step_size)
        self._x = lab_plant.lab_update(
            self._params, self._x, self.v, self.load, self.wind, step_size, self._rng, self._n_sub[step_size],
        )
