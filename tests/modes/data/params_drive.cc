// test fixture for tools/gen_model.py: the DRIVE rows of a plant parameter table
#define DRIVE(J, P, gear, kt_, res, jr, ifs, ilim, hdk, hdc, fc, fs, fv) something
      DRIVE(0, "j1.", 50, 0.09, 0.6, 2e-4, 12, 10, 3.1e4, 20, 3.0, 4.5, 1.5),
      DRIVE(1, "j2.", 80, 0.06, 1.2, 1e-4, 8, 6, 1.3e4, 8, 1.5, 2.25, 0.25),
