// Host stand-in for the arduino-esp32 WiFi library, see Arduino.h here.
#ifndef BODYPAD_STUB_WIFI_H
#define BODYPAD_STUB_WIFI_H

#include "Arduino.h"

typedef enum { WL_IDLE_STATUS = 0, WL_CONNECTED = 3, WL_DISCONNECTED = 6 } wl_status_t;
typedef enum { WIFI_OFF = 0, WIFI_STA = 1 } wifi_mode_t;

class IPAddress {
public:
    bool fromString(const char *address);
};

class WiFiClass {
public:
    bool mode(wifi_mode_t m);
    bool setSleep(bool enabled);
    wl_status_t begin(const char *ssid, const char *passphrase = NULL);
    wl_status_t status();
    bool reconnect();
    int8_t RSSI();
};
extern WiFiClass WiFi;

#endif
