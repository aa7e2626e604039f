// Linked into the programs that run OpenMPI or OSMesa (the Makefile's
// NO_LEAK_CHECK_APPS): in a build with AddressSanitizer (make
// test-sanitize, which leaves ASAN_OPTIONS without detect_leaks so that
// this default holds), LeakSanitizer is off for these processes only.
// AddressSanitizer's and UBSan's error checks stay on in them, and leak
// detection stays on in every other program.
//
// Why: LeakSanitizer reports, at exit, memory these libraries keep and never
// free, which no code of ours allocated:
//   arm_campaign, arm_tune  OpenMPI's tables of MCA components, allocated in
//                           MPI_Init by components that MPI_Finalize has
//                           dlclose()d by exit, so the stacks end in an
//                           unknown module and no suppression by library
//                           name matches them;
//   arm_render              OSMesa's context state, allocated under
//                           OSMesaMakeCurrent.
// Suppressing them by stack instead needs full unwinding
// (fast_unwind_on_malloc=0), which made test_render.sh run out of time.
// docs/ci.md, stage 3.
#if defined(__SANITIZE_ADDRESS__)
extern "C" const char* __asan_default_options();
extern "C" const char* __asan_default_options() { return "detect_leaks=0"; }
#endif
