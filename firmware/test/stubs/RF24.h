// Host stand-in for the RF24 library (nRF24/RF24 1.4.x, RF24.h), see Arduino.h here.
#ifndef BODYPAD_STUB_RF24_H
#define BODYPAD_STUB_RF24_H

#include "Arduino.h"

typedef uint16_t rf24_gpio_pin_t;
typedef enum { RF24_PA_MIN = 0, RF24_PA_LOW, RF24_PA_HIGH, RF24_PA_MAX, RF24_PA_ERROR } rf24_pa_dbm_e;
typedef enum { RF24_1MBPS = 0, RF24_2MBPS, RF24_250KBPS } rf24_datarate_e;
typedef enum { RF24_CRC_DISABLED = 0, RF24_CRC_8, RF24_CRC_16 } rf24_crclength_e;
#define RF24_SPI_SPEED 10000000

class RF24 {
public:
    RF24(rf24_gpio_pin_t _cepin, rf24_gpio_pin_t _cspin, uint32_t _spi_speed = RF24_SPI_SPEED);
    RF24(uint32_t _spi_speed = RF24_SPI_SPEED);
    bool begin(void);
    bool begin(rf24_gpio_pin_t _cepin, rf24_gpio_pin_t _cspin);
    bool isChipConnected();
    void startListening(void);
    void stopListening(void);
    bool available(void);
    bool available(uint8_t *pipe_num);
    void read(void *buf, uint8_t len);
    bool write(const void *buf, uint8_t len);
    void openWritingPipe(const uint8_t *address);
    void openReadingPipe(uint8_t number, const uint8_t *address);
    void setRetries(uint8_t delay, uint8_t count);
    void setChannel(uint8_t channel);
    void setAddressWidth(uint8_t a_width);
    void setPALevel(uint8_t level, bool lnaEnable = 1);
    bool setDataRate(rf24_datarate_e speed);
    void setCRCLength(rf24_crclength_e length);
    void setAutoAck(bool enable);
    void enableDynamicPayloads(void);
    uint8_t getDynamicPayloadSize(void);
};

#endif
