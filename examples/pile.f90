! A pile of the paper's set (a) from Fortran, through include/magpile.f90.
!
!   cargo build --release
!   gfortran -O2 include/magpile.f90 examples/pile.f90 target/release/libmagpile.a \
!            -lpthread -ldl -lm -o pile_f90
!   ./pile_f90 [insertions]
program pile
  use, intrinsic :: iso_c_binding
  use magpile
  implicit none
  type(magpile_config) :: cfg
  type(magpile_simulation) :: sim
  real(c_double), allocatable :: pos(:, :)
  integer(c_int64_t) :: n, left
  real(c_double) :: t
  integer :: k, insertions
  character(len=32) :: arg

  insertions = 600
  if (command_argument_count() >= 1) then
    call get_command_argument(1, arg)
    read (arg, *) insertions
  end if
  if (magpile_config_paper(MAGPILE_SET_A, 6.0_c_double, cfg, c_sizeof(cfg)) /= MAGPILE_OK) stop 1
  cfg%insertion_count = insertions
  if (magpile_simulation_create(cfg, sim) /= MAGPILE_OK) then
    print *, "create failed: ", magpile_last_error()
    stop 1
  end if
  do k = 1, insertions / 50 + 1
    if (magpile_sim_step(sim%handle, 50_c_int64_t * cfg%insertion_interval) /= MAGPILE_OK) then
      print *, "step failed: ", magpile_last_error()
      stop 1
    end if
    if (magpile_sim_get_particle_count(sim%handle, n) /= MAGPILE_OK) stop 1
    if (magpile_sim_get_outflow_total(sim%handle, left) /= MAGPILE_OK) stop 1
    if (magpile_sim_get_time(sim%handle, t) /= MAGPILE_OK) stop 1
    print '(a, f6.2, a, i5, a, i6)', "t = ", t, " s  particles ", n, "  left ", left
  end do
  if (magpile_simulation_positions(sim, pos) /= MAGPILE_OK) stop 1
  print '(a, f6.2, a)', "highest grain at ", maxval(pos(2, :)) / 0.8e-3_c_double, " D"
  call magpile_simulation_free(sim)
end program pile
