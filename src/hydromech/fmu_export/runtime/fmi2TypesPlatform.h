/* fmi2TypesPlatform.h - FMI 2.0 basic types for the "default" platform (FMI 2.0 standard, 2.1.2).
 * Written for hydromech from the type definitions in the standard. */
#ifndef fmi2TypesPlatform_h
#define fmi2TypesPlatform_h

#define fmi2TypesPlatform "default"

typedef void          *fmi2Component;            /* pointer to an FMU instance */
typedef void          *fmi2ComponentEnvironment; /* pointer to the importer's environment */
typedef void          *fmi2FMUstate;             /* pointer to a saved internal FMU state */
typedef unsigned int   fmi2ValueReference;
typedef double         fmi2Real;
typedef int            fmi2Integer;
typedef int            fmi2Boolean;
typedef char           fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char           fmi2Byte;

#define fmi2True  1
#define fmi2False 0

#endif
