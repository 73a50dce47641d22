// Host stand-in for the Wire (TwoWire) library, see Arduino.h here.
#ifndef BODYPAD_STUB_WIRE_H
#define BODYPAD_STUB_WIRE_H

#include "Arduino.h"

class TwoWire {
public:
    void begin();
#if defined(ARDUINO_ARCH_ESP32)
    bool begin(int sda, int scl, uint32_t frequency = 0);
#endif
    void setClock(uint32_t clock);
    void beginTransmission(uint8_t address);
    uint8_t endTransmission(void);
    uint8_t endTransmission(bool sendStop);
    uint8_t requestFrom(uint8_t address, uint8_t quantity);
    size_t write(uint8_t data);
    int read(void);
};
extern TwoWire Wire;

#endif
