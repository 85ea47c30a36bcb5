! magpile: Fortran 2003 interface to the C API in magpile.h, over iso_c_binding.
!
! Ship this source with the header and compile it with your own compiler (compiled .mod files
! are not portable between compilers). Conventions follow the header:
!  - every fallible function returns integer(c_int32_t) status; MAGPILE_OK = 0;
!  - uint64_t maps to integer(c_int64_t) (ids and counts stay below 2**63);
!  - 2-D vectors come interleaved: a positions buffer is real(c_double) :: pos(2, n);
!  - bulk queries take (buffer, capacity, needed); pass c_null_ptr and 0 to ask for the size;
!  - no logical in the interface: flags are integer(c_int32_t) 0/1.
! tests/fortran_module.rs checks that the constants and the config layout mirror magpile.h.
module magpile
  use, intrinsic :: iso_c_binding
  implicit none

  integer(c_int32_t), parameter :: MAGPILE_OK = 0
  integer(c_int32_t), parameter :: MAGPILE_NULL_POINTER = 1
  integer(c_int32_t), parameter :: MAGPILE_INVALID_ARGUMENT = 2
  integer(c_int32_t), parameter :: MAGPILE_OUTSIDE_BOX = 3
  integer(c_int32_t), parameter :: MAGPILE_OVERLAP = 4
  integer(c_int32_t), parameter :: MAGPILE_UNSTABLE = 5
  integer(c_int32_t), parameter :: MAGPILE_POISONED = 6
  integer(c_int32_t), parameter :: MAGPILE_BUFFER_TOO_SMALL = 7
  integer(c_int32_t), parameter :: MAGPILE_PANIC = 8
  integer(c_int32_t), parameter :: MAGPILE_NOT_FOUND = 9
  integer(c_int32_t), parameter :: MAGPILE_NO_DATA = 10
  integer(c_int32_t), parameter :: MAGPILE_ALPHA_GENERAL = 0
  integer(c_int32_t), parameter :: MAGPILE_ALPHA_REGULARIZED = 1
  integer(c_int32_t), parameter :: MAGPILE_FLOW_GAPS = 0
  integer(c_int32_t), parameter :: MAGPILE_FLOW_GRAINS = 1

  integer(c_int32_t), parameter :: MAGPILE_INSERTION_FIRED = 0
  integer(c_int32_t), parameter :: MAGPILE_INSERTION_GENTLE = 1
  integer(c_int32_t), parameter :: MAGPILE_BOTTOM_NONE = 0
  integer(c_int32_t), parameter :: MAGPILE_BOTTOM_STICKY = 1
  integer(c_int32_t), parameter :: MAGPILE_BOTTOM_ELASTIC = 2
  integer(c_int32_t), parameter :: MAGPILE_REMOVAL_OFF = 0
  integer(c_int32_t), parameter :: MAGPILE_REMOVAL_BEYOND_CUTOFF = 1
  integer(c_int32_t), parameter :: MAGPILE_REMOVAL_BEYOND_CUTOFF_BELOW_BOTTOM = 2
  integer(c_int32_t), parameter :: MAGPILE_SET_A = 0
  integer(c_int32_t), parameter :: MAGPILE_SET_B = 1
  integer(c_int32_t), parameter :: MAGPILE_SET_C = 2
  integer(c_int32_t), parameter :: MAGPILE_DIPOLE_UPDATE_EXACT = 0
  integer(c_int32_t), parameter :: MAGPILE_DIPOLE_UPDATE_BOUNDED = 1
  integer(c_int32_t), parameter :: MAGPILE_DOMAIN_DIAMETERS = 10000
  integer(c_int32_t), parameter :: MAGPILE_CONTACT_PAIR = 0
  integer(c_int32_t), parameter :: MAGPILE_CONTACT_WALL = 1
  integer(c_int32_t), parameter :: MAGPILE_DAMPING_EXPLICIT = 0
  integer(c_int32_t), parameter :: MAGPILE_DAMPING_CALIBRATED = 1
  integer(c_int32_t), parameter :: MAGPILE_LEFT_WALL_NONE = 0
  integer(c_int32_t), parameter :: MAGPILE_LEFT_WALL_FRICTIONAL = 1
  integer(c_int32_t), parameter :: MAGPILE_ALPHA_GIVEN = 0
  integer(c_int32_t), parameter :: MAGPILE_ALPHA_PAPER = 1
  integer(c_int32_t), parameter :: MAGPILE_DISTRIBUTION_SIZE = 0
  integer(c_int32_t), parameter :: MAGPILE_DISTRIBUTION_DURATION = 1

  integer(c_int32_t), parameter :: MAGPILE_VERSION_MAJOR = 0
  integer(c_int32_t), parameter :: MAGPILE_VERSION_MINOR = 3
  integer(c_int32_t), parameter :: MAGPILE_VERSION_PATCH = 0
  integer(c_int32_t), parameter :: MAGPILE_VERSION_NUMBER = 300

  ! MAGPILE_WALL_LEFT = UINT64_MAX and MAGPILE_WALL_BOTTOM = UINT64_MAX - 1 read as -1 and -2.
  integer(c_int64_t), parameter :: MAGPILE_WALL_LEFT = -1_c_int64_t
  integer(c_int64_t), parameter :: MAGPILE_WALL_BOTTOM = -2_c_int64_t

  ! Mirror of struct magpile_config (same order, same types). SI units; see magpile.h.
  type, bind(c) :: magpile_config
    integer(c_int64_t) :: struct_size
    integer(c_int64_t) :: seed
    real(c_double) :: time_step
    real(c_double) :: gravity
    real(c_double) :: density
    real(c_double) :: diameter_min
    real(c_double) :: diameter_max
    real(c_double) :: youngs_modulus
    real(c_double) :: poisson_ratio
    real(c_double) :: wall_youngs_modulus
    real(c_double) :: wall_poisson_ratio
    real(c_double) :: damping_constant
    real(c_double) :: restitution
    real(c_double) :: restitution_speed
    real(c_double) :: friction_particle
    real(c_double) :: friction_wall
    real(c_double) :: tangential_viscosity
    real(c_double) :: force_ratio
    real(c_double) :: force_ratio_gravity
    real(c_double) :: magnetic_cutoff_diameters
    real(c_double) :: bottom_length_diameters
    real(c_double) :: impact_speed
    real(c_double) :: fired_clearance_diameters
    real(c_double) :: insertion_wall_gap_diameters
    real(c_double) :: insertion_rest_speed
    real(c_double) :: side_wall_fraction
    real(c_double) :: max_speed
    integer(c_int64_t) :: insertion_count
    integer(c_int64_t) :: insertion_interval
    integer(c_int32_t) :: diameter_draws
    integer(c_int32_t) :: calibrate_damping
    integer(c_int32_t) :: left_wall
    integer(c_int32_t) :: bottom_mode
    integer(c_int32_t) :: removal
    integer(c_int32_t) :: insertion_mode
    integer(c_int64_t) :: magnetic_refresh_interval
    real(c_double) :: dipole_displacement_bound
    integer(c_int32_t) :: dipole_update
    integer(c_int32_t) :: reserved0
  end type magpile_config

  type, bind(c) :: magpile_contact
    integer(c_int64_t) :: a
    integer(c_int64_t) :: b
    real(c_double) :: normal_force
    real(c_double) :: tangential_force
  end type magpile_contact

  type, bind(c) :: magpile_energies
    real(c_double) :: kinetic
    real(c_double) :: gravitational
    real(c_double) :: elastic
    real(c_double) :: magnetic
  end type magpile_energies

  type, bind(c) :: magpile_insertion_stats
    integer(c_int64_t) :: inserted
    integer(c_int64_t) :: postponed_insertions
    integer(c_int64_t) :: postponed_steps
    integer(c_int64_t) :: shifted_insertions
  end type magpile_insertion_stats

  type, bind(c) :: magpile_outflow_event
    integer(c_int64_t) :: id
    integer(c_int64_t) :: step
  end type magpile_outflow_event

  type, bind(c) :: magpile_analysis_options
    integer(c_int64_t) :: struct_size
    integer(c_int64_t) :: sample_interval
    integer(c_int64_t) :: gap_threshold_steps
    real(c_double) :: alpha
    integer(c_int32_t) :: use_paper_alpha
    integer(c_int32_t) :: mode
  end type magpile_analysis_options

  type, bind(c) :: magpile_analysis_summary
    integer(c_int64_t) :: samples
    integer(c_int64_t) :: surface_samples
    integer(c_int64_t) :: steady_state_start_step
    real(c_double) :: particles_mean
    real(c_double) :: steady_state_drift_z
    real(c_double) :: angle_of_repose_deg
    real(c_double) :: angle_of_repose_err_deg
    real(c_double) :: roughness_d
    real(c_double) :: roughness_err_d
    real(c_double) :: last_angle_of_repose_deg
    real(c_double) :: last_roughness_d
    real(c_double) :: avalanche_flow_per_s
    real(c_double) :: avalanche_flow_err_per_s
    integer(c_int64_t) :: steady_avalanche_count
    integer(c_int64_t) :: avalanche_count
    integer(c_int32_t) :: steady_state_reached
    integer(c_int32_t) :: reserved
  end type magpile_analysis_summary

  type, bind(c) :: magpile_avalanche
    integer(c_int64_t) :: start_step
    integer(c_int64_t) :: end_step
    integer(c_int64_t) :: size
    integer(c_int64_t) :: duration_steps
    real(c_double) :: duration_s
  end type magpile_avalanche

  type, bind(c) :: magpile_histogram_bin
    real(c_double) :: lower
    real(c_double) :: upper
    real(c_double) :: centre
    real(c_double) :: density
    real(c_double) :: density_error
    integer(c_int64_t) :: count
  end type magpile_histogram_bin

  type, bind(c) :: magpile_stretched_exponential
    real(c_double) :: p0
    real(c_double) :: p0_error
    real(c_double) :: x0
    real(c_double) :: x0_error
    real(c_double) :: gamma
    real(c_double) :: gamma_error
    real(c_double) :: chi2
    integer(c_int64_t) :: dof
  end type magpile_stretched_exponential

  type, bind(c) :: magpile_size_duration
    integer(c_int64_t) :: size
    integer(c_int64_t) :: avalanches
    real(c_double) :: mean_duration_s
    real(c_double) :: std_error_s
  end type magpile_size_duration

  ! A simulation handle: wraps the opaque magpile_sim pointer.
  type :: magpile_simulation
    type(c_ptr) :: handle = c_null_ptr
  end type magpile_simulation

  interface
    ! size: c_sizeof(config), the size of this module's magpile_config (the ABI rule).
    function magpile_config_default(config, size) bind(c, name="magpile_config_default")
      import :: c_int32_t, c_size_t, magpile_config
      type(magpile_config), intent(out) :: config
      integer(c_size_t), value :: size
      integer(c_int32_t) :: magpile_config_default
    end function
    function magpile_config_paper(set, force_ratio, config, size) bind(c, name="magpile_config_paper")
      import :: c_int32_t, c_double, c_size_t, magpile_config
      integer(c_int32_t), value :: set
      real(c_double), value :: force_ratio
      type(magpile_config), intent(out) :: config
      integer(c_size_t), value :: size
      integer(c_int32_t) :: magpile_config_paper
    end function
    function magpile_config_empty(config, size) bind(c, name="magpile_config_empty")
      import :: c_int32_t, c_size_t, magpile_config
      type(magpile_config), intent(out) :: config
      integer(c_size_t), value :: size
      integer(c_int32_t) :: magpile_config_empty
    end function
    function magpile_sim_create(config, sim) bind(c, name="magpile_sim_create")
      import :: c_int32_t, c_ptr, magpile_config
      type(magpile_config), intent(in) :: config
      type(c_ptr), intent(out) :: sim
      integer(c_int32_t) :: magpile_sim_create
    end function
    subroutine magpile_sim_free(sim) bind(c, name="magpile_sim_free")
      import :: c_ptr
      type(c_ptr), value :: sim
    end subroutine
    function magpile_sim_add_particle(sim, x, y, vx, vy, omega, diameter, id) &
        bind(c, name="magpile_sim_add_particle")
      import :: c_int32_t, c_ptr, c_double, c_int64_t
      type(c_ptr), value :: sim
      real(c_double), value :: x, y, vx, vy, omega, diameter
      integer(c_int64_t), intent(out) :: id
      integer(c_int32_t) :: magpile_sim_add_particle
    end function
    function magpile_sim_step(sim, steps) bind(c, name="magpile_sim_step")
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: sim
      integer(c_int64_t), value :: steps
      integer(c_int32_t) :: magpile_sim_step
    end function
    function magpile_sim_set_force_ratio(sim, f) bind(c, name="magpile_sim_set_force_ratio")
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: sim
      real(c_double), value :: f
      integer(c_int32_t) :: magpile_sim_set_force_ratio
    end function
    function magpile_sim_get_config(sim, config, size) bind(c, name="magpile_sim_get_config")
      import :: c_int32_t, c_ptr, c_size_t, magpile_config
      type(c_ptr), value :: sim
      type(magpile_config), intent(out) :: config
      integer(c_size_t), value :: size
      integer(c_int32_t) :: magpile_sim_get_config
    end function
    function magpile_sim_get_time(sim, out) bind(c, name="magpile_sim_get_time")
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: sim
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_time
    end function
    function magpile_sim_get_step_count(sim, out) bind(c, name="magpile_sim_get_step_count")
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: sim
      integer(c_int64_t), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_step_count
    end function
    function magpile_sim_get_particle_count(sim, out) bind(c, name="magpile_sim_get_particle_count")
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: sim
      integer(c_int64_t), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_particle_count
    end function
    function magpile_sim_get_frozen_count(sim, out) bind(c, name="magpile_sim_get_frozen_count")
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: sim
      integer(c_int64_t), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_frozen_count
    end function
    function magpile_sim_get_outflow_total(sim, out) bind(c, name="magpile_sim_get_outflow_total")
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: sim
      integer(c_int64_t), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_outflow_total
    end function
    function magpile_sim_get_outflow_pending(sim, out) bind(c, name="magpile_sim_get_outflow_pending")
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: sim
      integer(c_int64_t), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_outflow_pending
    end function
    function magpile_sim_get_damping_constant(sim, out) bind(c, name="magpile_sim_get_damping_constant")
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: sim
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_damping_constant
    end function
    function magpile_sim_get_force_ratio(sim, out) bind(c, name="magpile_sim_get_force_ratio")
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: sim
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_force_ratio
    end function
    function magpile_sim_get_mean_diameter(sim, out) bind(c, name="magpile_sim_get_mean_diameter")
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: sim
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_mean_diameter
    end function
    function magpile_sim_get_bottom_length(sim, out) bind(c, name="magpile_sim_get_bottom_length")
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: sim
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_bottom_length
    end function
    function magpile_sim_get_energies(sim, out) bind(c, name="magpile_sim_get_energies")
      import :: c_int32_t, c_ptr, magpile_energies
      type(c_ptr), value :: sim
      type(magpile_energies), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_energies
    end function
    function magpile_sim_get_insertion_stats(sim, out) bind(c, name="magpile_sim_get_insertion_stats")
      import :: c_int32_t, c_ptr, magpile_insertion_stats
      type(c_ptr), value :: sim
      type(magpile_insertion_stats), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_insertion_stats
    end function
    ! Bulk queries: buffer is c_loc(array) or c_null_ptr, capacity in elements.
    function magpile_sim_get_ids(sim, buffer, capacity, needed) bind(c, name="magpile_sim_get_ids")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_ids
    end function
    function magpile_sim_get_positions(sim, buffer, capacity, needed) &
        bind(c, name="magpile_sim_get_positions")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_positions
    end function
    function magpile_sim_get_velocities(sim, buffer, capacity, needed) &
        bind(c, name="magpile_sim_get_velocities")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_velocities
    end function
    function magpile_sim_get_angular_velocities(sim, buffer, capacity, needed) &
        bind(c, name="magpile_sim_get_angular_velocities")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_angular_velocities
    end function
    function magpile_sim_get_diameters(sim, buffer, capacity, needed) &
        bind(c, name="magpile_sim_get_diameters")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_diameters
    end function
    function magpile_sim_get_forces(sim, buffer, capacity, needed) bind(c, name="magpile_sim_get_forces")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_forces
    end function
    function magpile_sim_get_torques(sim, buffer, capacity, needed) bind(c, name="magpile_sim_get_torques")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_torques
    end function
    function magpile_contact_stiffness(config, kind, d1, d2, k) bind(c, name="magpile_contact_stiffness")
      import :: c_int32_t, c_double, magpile_config
      type(magpile_config), intent(in) :: config
      integer(c_int32_t), value :: kind
      real(c_double), value :: d1, d2
      real(c_double), intent(out) :: k
      integer(c_int32_t) :: magpile_contact_stiffness
    end function
    function magpile_sim_get_frozen(sim, buffer, capacity, needed) bind(c, name="magpile_sim_get_frozen")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_frozen
    end function
    function magpile_sim_get_contacts(sim, buffer, capacity, needed) &
        bind(c, name="magpile_sim_get_contacts")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_contacts
    end function
    function magpile_sim_take_outflow(sim, buffer, capacity, taken, remaining) &
        bind(c, name="magpile_sim_take_outflow")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: taken, remaining
      integer(c_int32_t) :: magpile_sim_take_outflow
    end function
    function magpile_sim_get_particle(sim, id, position, velocity, omega, diameter, force, &
        torque) bind(c, name="magpile_sim_get_particle")
      import :: c_int32_t, c_ptr, c_int64_t, c_double
      type(c_ptr), value :: sim
      integer(c_int64_t), value :: id
      real(c_double), intent(out) :: position(2), velocity(2), omega, diameter, force(2), torque
      integer(c_int32_t) :: magpile_sim_get_particle
    end function
    function magpile_contact_damping_for_restitution(restitution, speed, diameter, density, &
        youngs_modulus, poisson_ratio, out) bind(c, name="magpile_contact_damping_for_restitution")
      import :: c_int32_t, c_double
      real(c_double), value :: restitution, speed, diameter, density, youngs_modulus, poisson_ratio
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: magpile_contact_damping_for_restitution
    end function
    function magpile_contact_restitution(stiffness, effective_mass, damping_constant, speed, out) &
        bind(c, name="magpile_contact_restitution")
      import :: c_int32_t, c_double
      real(c_double), value :: stiffness, effective_mass, damping_constant, speed
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: magpile_contact_restitution
    end function
    ! --- measurement ---
    function magpile_analysis_options_default(options, size) &
        bind(c, name="magpile_analysis_options_default")
      import :: c_int32_t, c_size_t, magpile_analysis_options
      type(magpile_analysis_options), intent(out) :: options
      integer(c_size_t), value :: size
      integer(c_int32_t) :: magpile_analysis_options_default
    end function
    function magpile_sim_enable_analysis(sim, options) bind(c, name="magpile_sim_enable_analysis")
      import :: c_int32_t, c_ptr, magpile_analysis_options
      type(c_ptr), value :: sim
      type(magpile_analysis_options), intent(in) :: options
      integer(c_int32_t) :: magpile_sim_enable_analysis
    end function
    function magpile_sim_get_surface(sim, ids, capacity, needed, angle_deg, roughness_d) &
        bind(c, name="magpile_sim_get_surface")
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: sim, ids
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      real(c_double), intent(out) :: angle_deg, roughness_d
      integer(c_int32_t) :: magpile_sim_get_surface
    end function
    function magpile_sim_get_analysis(sim, out) bind(c, name="magpile_sim_get_analysis")
      import :: c_int32_t, c_ptr, magpile_analysis_summary
      type(c_ptr), value :: sim
      type(magpile_analysis_summary), intent(out) :: out
      integer(c_int32_t) :: magpile_sim_get_analysis
    end function
    function magpile_sim_get_avalanches(sim, buffer, capacity, needed) &
        bind(c, name="magpile_sim_get_avalanches")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: sim, buffer
      integer(c_size_t), value :: capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_sim_get_avalanches
    end function
    function magpile_avalanches_from_events(events, n, gap_threshold_steps, time_step, buffer, &
        capacity, needed) bind(c, name="magpile_avalanches_from_events")
      import :: c_int32_t, c_ptr, c_size_t, c_int64_t, c_double
      type(c_ptr), value :: events, buffer
      integer(c_size_t), value :: n, capacity
      integer(c_int64_t), value :: gap_threshold_steps
      real(c_double), value :: time_step
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_avalanches_from_events
    end function
    function magpile_avalanches_size_distribution(avalanches, n, bins_per_decade, buffer, capacity, needed) &
        bind(c, name="magpile_avalanches_size_distribution")
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: avalanches, buffer
      integer(c_size_t), value :: n, capacity
      real(c_double), value :: bins_per_decade
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_avalanches_size_distribution
    end function
    function magpile_avalanches_duration_distribution(avalanches, n, bins_per_decade, buffer, capacity, &
        needed) bind(c, name="magpile_avalanches_duration_distribution")
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: avalanches, buffer
      integer(c_size_t), value :: n, capacity
      real(c_double), value :: bins_per_decade
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_avalanches_duration_distribution
    end function
    function magpile_avalanches_fit_stretched_exponential(avalanches, n, durations, bins_per_decade, out) &
        bind(c, name="magpile_avalanches_fit_stretched_exponential")
      import :: c_int32_t, c_ptr, c_size_t, c_double, magpile_stretched_exponential
      type(c_ptr), value :: avalanches
      integer(c_size_t), value :: n
      integer(c_int32_t), value :: durations
      real(c_double), value :: bins_per_decade
      type(magpile_stretched_exponential), intent(out) :: out
      integer(c_int32_t) :: magpile_avalanches_fit_stretched_exponential
    end function
    function magpile_avalanches_average_flow(avalanches, n, min_size, flow, flow_error) &
        bind(c, name="magpile_avalanches_average_flow")
      import :: c_int32_t, c_ptr, c_size_t, c_int64_t, c_double
      type(c_ptr), value :: avalanches
      integer(c_size_t), value :: n
      integer(c_int64_t), value :: min_size
      real(c_double), intent(out) :: flow, flow_error
      integer(c_int32_t) :: magpile_avalanches_average_flow
    end function
    function magpile_avalanches_flow_ratio(avalanches, n, count, flow, flow_error) &
        bind(c, name="magpile_avalanches_flow_ratio")
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: avalanches
      integer(c_size_t), value :: n
      integer(c_int32_t), value :: count
      real(c_double), intent(out) :: flow, flow_error
      integer(c_int32_t) :: magpile_avalanches_flow_ratio
    end function
    function magpile_avalanches_mean_duration_per_size(avalanches, n, buffer, capacity, needed) &
        bind(c, name="magpile_avalanches_mean_duration_per_size")
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: avalanches, buffer
      integer(c_size_t), value :: n, capacity
      integer(c_size_t), intent(out) :: needed
      integer(c_int32_t) :: magpile_avalanches_mean_duration_per_size
    end function
    function magpile_histogram_rescale(bins, n, force_ratio, beta, out) &
        bind(c, name="magpile_histogram_rescale")
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: bins, out
      integer(c_size_t), value :: n
      real(c_double), value :: force_ratio, beta
      integer(c_int32_t) :: magpile_histogram_rescale
    end function
    ! Surface analysis of a snapshot from any code: xyr(3, n) = x, y, r (m); frozen(n) 0/1 or
    ! c_null_ptr; boundary/surface index buffers are 0-based (C indices).
    function magpile_surface_analyze(xyr, n, frozen, bottom_length, alpha, use_paper_alpha, mode, &
        boundary, boundary_capacity, boundary_needed, surface, surface_capacity, surface_needed, &
        angle_deg, roughness_d) bind(c, name="magpile_surface_analyze")
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: xyr, frozen, boundary, surface
      integer(c_size_t), value :: n, boundary_capacity, surface_capacity
      real(c_double), value :: bottom_length, alpha
      integer(c_int32_t), value :: use_paper_alpha, mode
      integer(c_size_t), intent(out) :: boundary_needed, surface_needed
      real(c_double), intent(out) :: angle_deg, roughness_d
      integer(c_int32_t) :: magpile_surface_analyze
    end function
    function magpile_status_string_c(status) bind(c, name="magpile_status_string")
      import :: c_int32_t, c_ptr
      integer(c_int32_t), value :: status
      type(c_ptr) :: magpile_status_string_c
    end function
    function magpile_last_error_c(buf, capacity) bind(c, name="magpile_last_error")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: buf
      integer(c_size_t), value :: capacity
      integer(c_size_t) :: magpile_last_error_c
    end function
    function magpile_version_c() bind(c, name="magpile_version")
      import :: c_ptr
      type(c_ptr) :: magpile_version_c
    end function
    ! magpile_version_number() in C; renamed because Fortran names are case-insensitive and
    ! the parameter MAGPILE_VERSION_NUMBER (the header's version) takes the name.
    function magpile_library_version_number() bind(c, name="magpile_version_number")
      import :: c_int32_t
      integer(c_int32_t) :: magpile_library_version_number
    end function
    function magpile_c_strlen(s) bind(c, name="strlen")
      import :: c_ptr, c_size_t
      type(c_ptr), value :: s
      integer(c_size_t) :: magpile_c_strlen
    end function
  end interface

contains

  ! Fortran string from a static NUL-terminated C string.
  function c_to_fortran_string(p) result(s)
    type(c_ptr), intent(in) :: p
    character(len=:), allocatable :: s
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    n = int(magpile_c_strlen(p))
    call c_f_pointer(p, chars, [n])
    allocate(character(len=n) :: s)
    do i = 1, n
      s(i:i) = chars(i)
    end do
  end function

  ! Static text of a status code.
  function magpile_status_string(status) result(s)
    integer(c_int32_t), intent(in) :: status
    character(len=:), allocatable :: s
    s = c_to_fortran_string(magpile_status_string_c(status))
  end function

  ! Message of the last failed call on this thread.
  function magpile_last_error() result(s)
    character(len=:), allocatable :: s
    character(kind=c_char), allocatable, target :: buf(:)
    integer(c_size_t) :: n
    integer :: i
    n = magpile_last_error_c(c_null_ptr, 0_c_size_t)
    allocate(buf(n + 1))
    n = magpile_last_error_c(c_loc(buf), int(size(buf), c_size_t))
    allocate(character(len=n) :: s)
    do i = 1, int(n)
      s(i:i) = buf(i)
    end do
  end function

  ! Library version "MAJOR.MINOR.PATCH".
  function magpile_version() result(s)
    character(len=:), allocatable :: s
    s = c_to_fortran_string(magpile_version_c())
  end function

  ! Creates a simulation wrapped in the derived type.
  function magpile_simulation_create(config, sim) result(status)
    type(magpile_config), intent(in) :: config
    type(magpile_simulation), intent(out) :: sim
    integer(c_int32_t) :: status
    status = magpile_sim_create(config, sim%handle)
  end function

  ! Frees the simulation (harmless when never created or already freed).
  subroutine magpile_simulation_free(sim)
    type(magpile_simulation), intent(inout) :: sim
    call magpile_sim_free(sim%handle)
    sim%handle = c_null_ptr
  end subroutine

  ! Positions as pos(2, n), allocated to the current particle count.
  function magpile_simulation_positions(sim, pos) result(status)
    type(magpile_simulation), intent(in) :: sim
    real(c_double), allocatable, target, intent(out) :: pos(:, :)
    integer(c_int32_t) :: status
    integer(c_size_t) :: needed, capacity
    needed = 0
    status = magpile_sim_get_positions(sim%handle, c_null_ptr, 0_c_size_t, needed)
    if (status /= MAGPILE_OK) return
    allocate(pos(2, needed / 2))
    capacity = needed
    status = magpile_sim_get_positions(sim%handle, c_loc(pos), capacity, needed)
  end function

  ! Diameters, allocated to the current particle count.
  function magpile_simulation_diameters(sim, d) result(status)
    type(magpile_simulation), intent(in) :: sim
    real(c_double), allocatable, target, intent(out) :: d(:)
    integer(c_int32_t) :: status
    integer(c_size_t) :: needed, capacity
    needed = 0
    status = magpile_sim_get_diameters(sim%handle, c_null_ptr, 0_c_size_t, needed)
    if (status /= MAGPILE_OK) return
    allocate(d(needed))
    capacity = needed
    status = magpile_sim_get_diameters(sim%handle, c_loc(d), capacity, needed)
  end function
end module magpile
