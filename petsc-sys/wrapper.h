#include <petsc.h>
#include <petscdmplex.h>
#include <petscviewerhdf5.h>
