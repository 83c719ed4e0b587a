/* PETSc's private TS header, for the layout of `struct _p_TS` only (its `data` pointer and the
   restart flag): rmt-petsc carries TSBDF's history across a change of mesh, which PETSc 3.18's
   public API cannot do. */
#include <petsc/private/tsimpl.h>
