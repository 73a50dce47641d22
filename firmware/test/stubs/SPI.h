// Host stand-in for the SPI library, see Arduino.h here.
#ifndef BODYPAD_STUB_SPI_H
#define BODYPAD_STUB_SPI_H
#include "Arduino.h"
#endif
