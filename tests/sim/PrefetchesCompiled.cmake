# Checks that the engine's look-ahead prefetch pipeline survived compilation. GCC judges a
# function made only of prefetches pure and deletes its calls (sim/LookAhead.hpp):
# a refactor can drop the whole pipeline without changing any result, so no other test sees
# it, and only the bench at N >= 3 x 10^4 would show it. LookAhead's members are always
# inlined into the engine's runUntil, which therefore holds their prefetch instructions (27 with
# GCC 12; 1 remains without the pipeline).
#   cmake -DOBJDUMP=... -DLIBRARY=... -P PrefetchesCompiled.cmake
set(symbol _ZN9grainreel3sim7EngineTINS0_11LadderQueueEE8runUntilEd)  # EngineT<LadderQueue>::runUntil
set(minimum 20)
execute_process(COMMAND ${OBJDUMP} -d --disassemble=${symbol} ${LIBRARY}
                OUTPUT_VARIABLE listing RESULT_VARIABLE failed)
if(failed)
  message(FATAL_ERROR "${OBJDUMP} could not disassemble ${LIBRARY}")
endif()
string(REGEX MATCHALL "\tprefetch[a-z0-9]*" prefetches "${listing}")
list(LENGTH prefetches count)
if(count LESS minimum)
  message(FATAL_ERROR "runUntil holds ${count} prefetch instructions, fewer than ${minimum}: "
                      "the look-ahead pipeline was compiled away (see sim/LookAhead.hpp)")
endif()
message(STATUS "runUntil holds ${count} prefetch instructions")
