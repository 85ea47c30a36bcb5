! A short pile from Fortran through include/magpile.f90: a 6 D bottom at f = 6, 120 fired
! insertions. Checks the bookkeeping (inserted = in system + left), that no two grains overlap
! by more than a Hertz contact allows (5 % of a radius under a pile's weight is already far
! beyond the ~1 % measured in this pile), that the grains stay in the box, that errors
! come back as codes with messages, and that the header's version matches the library.
program test_pile
  use, intrinsic :: iso_c_binding
  use magpile
  implicit none
  type(magpile_config) :: cfg
  type(magpile_simulation) :: sim
  type(magpile_insertion_stats) :: stats
  type(magpile_energies) :: energy
  type(magpile_analysis_options) :: aopts
  type(magpile_analysis_summary) :: summary
  type(magpile_avalanche), allocatable, target :: avalanches(:)
  integer(c_size_t) :: nav, cap
  integer(c_int32_t) :: status
  real(c_double), allocatable :: pos(:, :), d(:)
  integer(c_int64_t) :: n, left, id
  real(c_double) :: length, dist, worst, moment, u_check, flow, flow_err, gaps, tau
  integer :: i, j, failures, big

  failures = 0
  call check(magpile_library_version_number() == MAGPILE_VERSION_NUMBER, "header and library versions agree")
  call ok(magpile_config_paper(MAGPILE_SET_A, 6.0_c_double, cfg, c_sizeof(cfg)))
  cfg%bottom_length_diameters = 6.0_c_double
  cfg%insertion_count = 120
  call ok(magpile_simulation_create(cfg, sim))
  call ok(magpile_analysis_options_default(aopts, c_sizeof(aopts)))
  call ok(magpile_sim_enable_analysis(sim%handle, aopts))

  ! Bad input: a clear code and message, nothing else happens.
  call check(magpile_sim_add_particle(sim%handle, -1.0_c_double, 0.01_c_double, 0.0_c_double, &
       0.0_c_double, 0.0_c_double, 0.8e-3_c_double, id) == MAGPILE_OUTSIDE_BOX, "outside the box refused")
  call check(index(magpile_last_error(), "left wall") > 0, "message names the wall")
  call check(magpile_status_string(MAGPILE_OVERLAP) == "particles overlap", "status text")

  call ok(magpile_sim_step(sim%handle, 120_c_int64_t * 3000_c_int64_t + 50000_c_int64_t))
  call ok(magpile_sim_get_insertion_stats(sim%handle, stats))
  call ok(magpile_sim_get_particle_count(sim%handle, n))
  call ok(magpile_sim_get_outflow_total(sim%handle, left))
  call ok(magpile_sim_get_bottom_length(sim%handle, length))
  call ok(magpile_sim_get_energies(sim%handle, energy))
  print '(a, i0, a, i0, a, i0)', "inserted ", stats%inserted, ", in system ", n, ", left ", left
  call check(stats%inserted == 120, "all inserted")
  call check(stats%inserted == n + left, "inserted = in system + left")
  call check(left > 30, "grains leave over the open end")

  ! The run measured itself every 500 steps; avalanches are consistent with the outflow.
  call ok(magpile_sim_get_analysis(sim%handle, summary))
  call check(summary%samples == (120 * 3000 + 50000) / 500, "one sample every 500 steps")
  nav = 0
  call ok(magpile_sim_get_avalanches(sim%handle, c_null_ptr, 0_c_size_t, nav))
  allocate(avalanches(max(nav, 1_c_size_t)))
  cap = nav
  call ok(magpile_sim_get_avalanches(sim%handle, c_loc(avalanches), cap, nav))
  call check(sum(avalanches(1:nav)%size) <= left, "avalanches hold at most the grains that left")
  call check(nav > 0, "grains left in avalanches")
  print '(a, i0, a, i0)', "samples ", summary%samples, ", avalanches ", nav
  ! The flow read as sum(s - 1)/sum(tau) over the avalanches of two grains or more, summed here
  ! in the same order as the library does: equal to rounding (1e-12 relative).
  gaps = 0.0_c_double
  tau = 0.0_c_double
  big = 0
  do i = 1, int(nav)
    if (avalanches(i)%size >= 2) then
      gaps = gaps + real(avalanches(i)%size - 1, c_double)
      tau = tau + avalanches(i)%duration_s
      big = big + 1
    end if
  end do
  status = magpile_avalanches_flow_ratio(c_loc(avalanches), nav, MAGPILE_FLOW_GAPS, flow, flow_err)
  if (big >= 2 .and. tau > 0.0_c_double) then
    call check(status == MAGPILE_OK, "flow ratio computed")
    call check(abs(flow - gaps / tau) <= 1.0e-12_c_double * gaps / tau, "flow ratio = sum(s - 1)/sum(tau)")
    call check(flow_err >= 0.0_c_double, "flow ratio error")
    print '(a, f8.1, a, f6.1, a, i0, a)', "flow sum(s-1)/sum(tau) ", flow, " +- ", flow_err, &
         " /s over ", big, " avalanches"
  else
    call check(status == MAGPILE_NO_DATA, "too few avalanches for a flow: no data")
  end if
  call check(magpile_avalanches_flow_ratio(c_loc(avalanches), nav, 7_c_int32_t, flow, flow_err) &
       == MAGPILE_INVALID_ARGUMENT, "bad flow reading refused")

  ! Too small a buffer: the needed length comes back, nothing else is written.
  if (nav > 1) then
    cap = 1
    status = magpile_sim_get_avalanches(sim%handle, c_loc(avalanches), cap, nav)
    call check(status == MAGPILE_BUFFER_TOO_SMALL, "buffer too small reported")
  end if

  call ok(magpile_simulation_positions(sim, pos))
  call ok(magpile_simulation_diameters(sim, d))
  call check(size(pos, 2) == n .and. size(d) == n, "array sizes")
  worst = 0.0_c_double
  do i = 1, int(n)
    call check(pos(1, i) > 0.0_c_double, "right of the wall")
    ! Not inside the bottom plate (segment y = 0, 0 <= x <= L); chains may hang below the corner.
    dist = hypot(pos(1, i) - min(max(pos(1, i), 0.0_c_double), length), pos(2, i))
    call check(dist >= 0.95_c_double * 0.5_c_double * d(i), "not inside the bottom plate")
    do j = i + 1, int(n)
      dist = hypot(pos(1, i) - pos(1, j), pos(2, i) - pos(2, j))
      worst = max(worst, (0.5_c_double * (d(i) + d(j)) - dist) / (0.5_c_double * min(d(i), d(j))))
    end do
  end do
  print '(a, es10.3)', "deepest overlap / radius: ", worst

  ! The magnetic energy the library reports equals the paper's dipole energy summed here over
  ! all pairs within the cutoff: U = (mu0/4pi) S_i S_j (1 - 3 (dy/r)^2) / r^3 with
  ! S = M pi d^3 / 6 and M^2 = f rho g Dmean / (pi mu0/4pi) (head-to-tail force f m g at
  ! contact). Same formula, different summation order: 1e-9 relative.
  moment = sqrt(6.0_c_double * 7500.0_c_double * 9.8_c_double * 0.8e-3_c_double &
       / (3.14159265358979324_c_double * 1.0e-7_c_double))
  u_check = 0.0_c_double
  do i = 1, int(n)
    do j = i + 1, int(n)
      dist = hypot(pos(1, i) - pos(1, j), pos(2, i) - pos(2, j))
      if (dist < 6.25_c_double * 0.8e-3_c_double) then
        u_check = u_check + 1.0e-7_c_double &
             * (moment * 3.14159265358979324_c_double * d(i)**3 / 6.0_c_double) &
             * (moment * 3.14159265358979324_c_double * d(j)**3 / 6.0_c_double) &
             * (1.0_c_double - 3.0_c_double * ((pos(2, i) - pos(2, j)) / dist)**2) / dist**3
      end if
    end do
  end do
  print '(a, es12.5, a, es12.5)', "magnetic energy ", energy%magnetic, ", recomputed ", u_check
  call check(n < 2 .or. abs(energy%magnetic) > 0.0_c_double, "dipoles interact")
  call check(abs(energy%magnetic - u_check) <= 1.0e-9_c_double * max(abs(u_check), 1.0e-30_c_double), &
       "magnetic energy = the dipole formula summed over pairs")
  call check(worst < 0.05_c_double, "no overlap beyond what the Hertz contact allows")

  call magpile_simulation_free(sim)
  call magpile_simulation_free(sim)   ! second free is harmless
  if (failures > 0) then
    print '(i0, a)', failures, " check(s) failed"
    error stop 1
  end if
  print '(a)', "test_pile (Fortran): all checks passed"

contains

  subroutine ok(status)
    integer(c_int32_t), intent(in) :: status
    if (status /= MAGPILE_OK) then
      print '(a, i0, a, a)', "unexpected status ", status, ": ", magpile_last_error()
      error stop 1
    end if
  end subroutine

  subroutine check(cond, what)
    logical, intent(in) :: cond
    character(len=*), intent(in) :: what
    if (.not. cond) then
      print '(a, a)', "check failed: ", what
      failures = failures + 1
    end if
  end subroutine
end program test_pile
