# Modules in dependency order; a module may only depend on modules listed before it
# (core -> camera -> io -> feature -> dynamic -> place -> map -> optim -> tracking -> mapping -> loop -> system). See docs/architecture.md.
add_subdirectory(core)
add_subdirectory(camera)
add_subdirectory(io)
add_subdirectory(feature)
add_subdirectory(dynamic)
add_subdirectory(place)
add_subdirectory(map)
add_subdirectory(optim)
add_subdirectory(tracking)
add_subdirectory(mapping)
add_subdirectory(loop)
add_subdirectory(system)
