/* plant_eom.h - the generated equations of motion (plant_eom.c, gyrocart.model.codegen):
 * the mass matrix M (upper triangle M00 M01 M02 M11 M12 M22) and right-hand side F of
 * M qdd = F, q = (phi, alpha, theta), at a state and the generalized forces. */
#ifndef GYROCART_PLANT_EOM_H
#define GYROCART_PLANT_EOM_H

#include "plant_c.h"

void plant_eom_single(const plant_params *p, double phi, double alpha, double phid,
                      double alphad, double Omega, double F_d, double M_u, double M_w,
                      double M[6], double F[3]);
void plant_eom_double(const plant_params *p, double phi, double alpha, double phid,
                      double alphad, double Omega, double F_d, double M_u, double M_w,
                      double M[6], double F[3]);

#endif
