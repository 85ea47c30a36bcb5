//! The particle store: structure of arrays, stable ids, swap-remove.

/// Identifier of a grain, stable for its whole life (never reused).
pub type ParticleId = u64;

/// State of all grains, one vector per quantity (SI units). Private to the engine: the public
/// API hands out copies, never this layout.
#[derive(Clone, Debug, Default)]
pub(crate) struct Particles {
    pub id: Vec<ParticleId>,
    /// Centre (m).
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Leap-frog velocity at the half step t − dt/2 (m/s).
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// Time-centred estimate v(t) = v(t − dt/2) + a(t − dt)·dt/2 (m/s), used by the damping
    /// and friction laws and reported to users.
    pub vx_est: Vec<f64>,
    pub vy_est: Vec<f64>,
    /// Angular velocity about z (rad/s), counter-clockwise positive.
    pub omega: Vec<f64>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1/I with I = (2/5)·m·R² (1/(kg·m²)).
    pub inv_inertia: Vec<f64>,
    /// Scaled magnetic moment q = S·√(3μ₀/4π).
    pub moment: Vec<f64>,
    /// 0 frozen on the sticky bottom, 0.5 just added (first kick is a half kick), 1 moving.
    pub mobility: Vec<f64>,
    /// Total force (N) and torque (N·m) of the last force evaluation.
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub torque: Vec<f64>,
    /// Σ|F_n| over the grain's contacts (N), input of the side-wall model.
    pub normal_sum: Vec<f64>,
}

/// Everything needed to create one grain.
pub(crate) struct NewGrain {
    pub id: ParticleId,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub omega: f64,
    pub radius: f64,
    pub mass: f64,
    pub moment: f64,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn push(&mut self, g: NewGrain) {
        self.id.push(g.id);
        self.x.push(g.x);
        self.y.push(g.y);
        self.vx.push(g.vx);
        self.vy.push(g.vy);
        self.vx_est.push(g.vx);
        self.vy_est.push(g.vy);
        self.omega.push(g.omega);
        self.radius.push(g.radius);
        self.mass.push(g.mass);
        self.inv_mass.push(1.0 / g.mass);
        self.inv_inertia
            .push(1.0 / (0.4 * g.mass * g.radius * g.radius));
        self.moment.push(g.moment);
        self.mobility.push(0.5);
        self.fx.push(0.0);
        self.fy.push(0.0);
        self.torque.push(0.0);
        self.normal_sum.push(0.0);
    }

    /// Removes grain `i` by moving the last grain into its slot.
    pub fn swap_remove(&mut self, i: usize) {
        self.id.swap_remove(i);
        self.x.swap_remove(i);
        self.y.swap_remove(i);
        self.vx.swap_remove(i);
        self.vy.swap_remove(i);
        self.vx_est.swap_remove(i);
        self.vy_est.swap_remove(i);
        self.omega.swap_remove(i);
        self.radius.swap_remove(i);
        self.mass.swap_remove(i);
        self.inv_mass.swap_remove(i);
        self.inv_inertia.swap_remove(i);
        self.moment.swap_remove(i);
        self.mobility.swap_remove(i);
        self.fx.swap_remove(i);
        self.fy.swap_remove(i);
        self.torque.swap_remove(i);
        self.normal_sum.swap_remove(i);
    }

    pub fn is_frozen(&self, i: usize) -> bool {
        self.mobility[i] == 0.0
    }

    pub fn freeze(&mut self, i: usize) {
        self.mobility[i] = 0.0;
        self.vx[i] = 0.0;
        self.vy[i] = 0.0;
        self.vx_est[i] = 0.0;
        self.vy_est[i] = 0.0;
        self.omega[i] = 0.0;
    }
}

impl Particles {
    /// Saves every per-grain array for a checkpoint.
    pub(crate) fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.u64s(&self.id);
        for v in [
            &self.x,
            &self.y,
            &self.vx,
            &self.vy,
            &self.vx_est,
            &self.vy_est,
            &self.omega,
            &self.radius,
            &self.mass,
            &self.inv_mass,
            &self.inv_inertia,
            &self.moment,
            &self.mobility,
            &self.fx,
            &self.fy,
            &self.torque,
            &self.normal_sum,
        ] {
            w.f64s(v);
        }
    }

    /// Restores the arrays saved by [`Particles::save`].
    pub(crate) fn load(r: &mut crate::checkpoint::Reader<'_>) -> crate::Result<Particles> {
        let id = r.u64s("grain ids")?;
        let mut next = || r.f64s("grain arrays");
        let p = Particles {
            x: next()?,
            y: next()?,
            vx: next()?,
            vy: next()?,
            vx_est: next()?,
            vy_est: next()?,
            omega: next()?,
            radius: next()?,
            mass: next()?,
            inv_mass: next()?,
            inv_inertia: next()?,
            moment: next()?,
            mobility: next()?,
            fx: next()?,
            fy: next()?,
            torque: next()?,
            normal_sum: next()?,
            id,
        };
        let n = p.id.len();
        let lens = [
            p.x.len(),
            p.y.len(),
            p.vx.len(),
            p.vy.len(),
            p.vx_est.len(),
            p.vy_est.len(),
            p.omega.len(),
            p.radius.len(),
            p.mass.len(),
            p.inv_mass.len(),
            p.inv_inertia.len(),
            p.moment.len(),
            p.mobility.len(),
            p.fx.len(),
            p.fy.len(),
            p.torque.len(),
            p.normal_sum.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(crate::Error::InvalidArgument(
                "checkpoint is corrupt: grain arrays of different lengths".into(),
            ));
        }
        Ok(p)
    }
}
