"""TcpaLabPlant FMU: the virtual bench of tcpa_fmi.models.lab_plant."""

# pythonfmu's loader finds the slave by the literal text "class <Name>(Fmi2Slave):",
# so the shared base class is imported under that name.
from tcpa_fmi.fmu.slave import STEP_SIZE, ModelSlave as Fmi2Slave
from tcpa_fmi.fmu import interfaces
from tcpa_fmi.models import lab_plant


class TcpaLabPlant(Fmi2Slave):
    """Nonlinear thermal + mechanical TCPA with coil contact and seeded sensor noise (SPEC 1.2)."""

    interface = interfaces.load("TcpaLabPlant")

    def configure(self):
        params = lab_plant.LabPlantParams(
            Cv=self.Cv, R0=self.R0, alpha_R=self.alpha_R, Sc=self.Sc,
            h0=self.h0, h_nat=self.h_nat, h_wind=self.h_wind,
            m=self.m, d=self.d, k=self.k, c=self.c, y_max=self.y_max,
            sigma=self.sigma, seed=self.seed, T_amb=self.T_amb,
        )
        problems = params.problems()
        if not problems:
            self._params = params
            self._n_sub = {STEP_SIZE: lab_plant.substeps(params, STEP_SIZE)}
        return problems

    def restart(self):
        self._rng = lab_plant.make_rng(self._params)
        self._x = lab_plant.initial_state(self._params, self._rng)

    def outputs(self):
        x = self._x
        self.y, self.y_true, self.T = lab_plant.lab_output(self._params, x)
        self.dT, self.y_dot = x.dT, x.y_dot

    def advance(self, current_time, step_size):
        n_sub = self._n_sub.get(step_size)
        if n_sub is None:
            n_sub = self._n_sub[step_size] = lab_plant.substeps(self._params, step_size)
        self._x = lab_plant.lab_update(
            self._params, self._x, self.v, self.load, self.wind, step_size, self._rng, n_sub,
        )
