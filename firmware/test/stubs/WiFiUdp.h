// Host stand-in for the arduino-esp32 WiFiUDP class, see Arduino.h here.
#ifndef BODYPAD_STUB_WIFIUDP_H
#define BODYPAD_STUB_WIFIUDP_H

#include "WiFi.h"

class WiFiUDP {
public:
    int beginPacket(IPAddress ip, uint16_t port);
    int endPacket();
    size_t write(uint8_t byte);
    size_t write(const uint8_t *buffer, size_t size);
};

#endif
